// The C++ unit tests of the core (doctest): what the Python tests cannot reach through the bindings -- error
// paths and the hot path's allocations. Built by CMake when doctest is found, run by `make test`.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>
