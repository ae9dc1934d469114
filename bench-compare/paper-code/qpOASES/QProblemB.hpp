// See ../qpOASES.hpp.
#include "../qpOASES.hpp"
