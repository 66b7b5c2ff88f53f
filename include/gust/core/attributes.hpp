// Compiler attributes that steer inlining on gust's hot paths (empty on compilers without them).
#pragma once

// For code that runs only when something is wrong or out of range (formatting a validation
// failure, wrapping an angle that is not already in range): kept out of line so that each
// call site stays a compare and a branch.
#if defined(__GNUC__) || defined(__clang__)
#define GUST_COLD __attribute__((noinline, cold))
#else
#define GUST_COLD
#endif

// The unrolled numerics kernels are compiled once per translation unit rather than inlined into
// each caller: the call costs nothing next to an N×N sweep, and the compile time stays flat.
#if defined(__GNUC__) || defined(__clang__)
#define GUST_KERNEL __attribute__((noinline))
#else
#define GUST_KERNEL
#endif

// A small function on a hot path whose inlining the compiler's size heuristics drop when its
// caller grows a little (the UKF transition's quaternion step, called once per sigma point; the
// normalisation and division helpers of core/types.hpp): the call and the lost scheduling
// across it cost more than the function's body.
#if defined(__GNUC__) || defined(__clang__)
#define GUST_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define GUST_ALWAYS_INLINE inline
#endif
