// The ONE translation unit of gust_tests_mpc that defines the counting global operator
// new/delete (tests/helpers/alloc_counter.hpp). Holds no test cases.
#define GUST_TEST_ALLOC_COUNTER_DEFINE_OPERATORS
#include "helpers/alloc_counter.hpp"
