#pragma once
// a·b + acc and acc − a·b rounded once (one fused multiply-add) where the
// target has FMA, else the product and the sum rounded apart: what GCC makes
// of `acc += a * b` when it contracts it (-ffp-contract=fast, the default).
// Whether it does depends on how a loop is inlined or vectorised, so code
// that must repeat another loop's bits (a threaded form of a serial loop)
// asks for the fused form explicitly.
#include <cmath>

namespace gouge {

inline double plus_product(double acc, double a, double b) {
#ifdef __FP_FAST_FMA
    return std::fma(a, b, acc);
#else
    return acc + a * b;
#endif
}

inline double minus_product(double acc, double a, double b) {
#ifdef __FP_FAST_FMA
    return std::fma(-a, b, acc);
#else
    return acc - a * b;
#endif
}

}  // namespace gouge
