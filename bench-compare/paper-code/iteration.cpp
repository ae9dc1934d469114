// Times one iteration (backward loop + forward loop) of the paper's C++ DDP code on its own
// romeo_actuator problem with T = 100 knots, from the rollout of zero controls.
// Built by run.sh against a checkout of stack-of-tasks/ddp-actuator-solver; this file is
// Sinew's harness, the solver and model are that repository's.
#include <Eigen/Dense>
#include <Eigen/StdVector>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>
// The solver's loops are protected members; the harness calls them one at a time.
#define protected public
#include <ddp-actuator-solver/ddpsolver.hh>
#include "ddp-actuator-solver/romeo_actuator/costfunctionromeoactuator.hh"
#include "ddp-actuator-solver/romeo_actuator/romeosimpleactuator.hh"
#undef protected

int main() {
  DDPSolver<double, 4, 1>::stateVec_t xinit, xDes;
  xinit << 0.0, 0.0, 0.0, 0.0;  // its [q, q̇, θm, θ̇m]
  xDes << 1.0, 0.0, 0.0, 0.0;
  unsigned int T = 100;
  double dt = 1e-3;
  unsigned int iterMax = 100;
  double stopCrit = 0.01;
  RomeoSimpleActuator model(dt);
  CostFunctionRomeoActuator cost;
  DDPSolver<double, 4, 1> solver(model, cost, DISABLE_FULLDDP, DISABLE_QPBOX);
  solver.FirstInitSolver(xinit, xDes, T, dt, iterMax, stopCrit);
  solver.initTrajectory();  // zero controls and their rollout
  // Every timed iteration starts from the same held trajectory (the lists are not swapped).
  double best = 1e9, sink = 0.0;
  for (int batch = 0; batch < 400; batch++) {
    auto started = std::chrono::steady_clock::now();
    for (int i = 0; i < 50; i++) {
      solver.backwardLoop();
      solver.forwardLoop();
      sink += solver.getLastCommand()(0);
    }
    std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - started;
    best = std::min(best, elapsed.count() / 50);
  }
  std::printf("{\"iteration_us\": %.3f, \"checksum\": %.6g}\n", best * 1e6, sink);
  return 0;
}
