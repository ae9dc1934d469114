// A stand-in for the qpOASES headers that the paper code includes: with its box-QP off
// (DISABLE_QPBOX) the QP is never called, so these declarations only let it compile.
#pragma once
#define USING_NAMESPACE_QPOASES
typedef double real_t;
typedef int int_t;
enum PrintLevel { PL_LOW };
enum BooleanType { BT_FALSE, BT_TRUE };
enum SubjectToStatus { ST_INACTIVE };
struct Options { PrintLevel printLevel; BooleanType enableRegularisation; SubjectToStatus initialStatusBounds; int numRefinementSteps; int enableCholeskyRefactorisation; };
struct QProblemB { QProblemB(int) {} void setOptions(const Options&) {} int init(const real_t*, const real_t*, const real_t*, const real_t*, int_t&) { return 0; } void getPrimalSolution(real_t*) {} };
