// Would single precision pay in pass 1 of the contact loop? The pass's
// arithmetic (distance, sqrt, division, normal and tangential law) in float
// against the same code in double, on the pairs of a compacted 4k layer, with
// what must stay double kept double in both: positions are read and their
// difference taken in double (a difference of two ~10 d̄ coordinates must
// resolve overlaps of 1e-3 d̄), and the springs are stored in double. The
// ceiling this measures is the arithmetic's: gathers and stores are the
// same in both variants. Built by hand (not part of the project's build):
//   g++ -O3 -march=native -fno-math-errno -Iserver bench/single_precision.cpp \
//       build/server/core/libgouge_core.a -o build/single_precision -pthread
//   build/single_precision 4000 2000 7
// Prints the median time of a pass over all pairs for each variant, their
// ratio, and the largest relative difference of the forces.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/grains/contact_law.h"
#include "core/grains/neighbours.h"
#include "core/preparation/packing.h"

namespace {

using gouge::Grains;

// One pass of the contact law in arithmetic type T over pairs [0, n); the
// same select-based, branch-free form as pass 1 (contacts.cpp).
template <class T>
__attribute__((noinline)) void pass(int n, double box_length, double dt, double k_n, double k_t, double mu_g,
                                    const double* __restrict x, const double* __restrict z,
                                    const double* __restrict vx, const double* __restrict vz,
                                    const double* __restrict omega, const double* __restrict radius,
                                    const std::int32_t* __restrict owner, const std::int32_t* __restrict partner,
                                    const double* __restrict damping, double* __restrict shear,
                                    double* __restrict fcx, double* __restrict fcz) {
    const double inv_l = 1.0 / box_length;
    for (int k = 0; k < n; ++k) {
        const int i = owner[k], j = partner[k];
        const double dxd = x[i] - x[j];
        const T dx = static_cast<T>(dxd - box_length * std::nearbyint(dxd * inv_l));
        const T dz = static_cast<T>(z[i] - z[j]);
        const T ri = static_cast<T>(radius[i]), rj = static_cast<T>(radius[j]);
        const T reach = ri + rj;
        const T r2 = dx * dx + dz * dz;
        const bool touching = r2 < reach * reach;
        const T r = std::sqrt(r2);
        const T inv_r = T(1) / r;
        const T nx = dx * inv_r, nz = dz * inv_r;
        const T dvx = static_cast<T>(vx[i] - vx[j]), dvz = static_cast<T>(vz[i] - vz[j]);
        const T v_n = dvx * nx + dvz * nz;
        const T v_t = -dvx * nz + dvz * nx - static_cast<T>(ri * omega[i] + rj * omega[j]);
        const T f_n = std::max(T(0), static_cast<T>(k_n) * (reach - r) - static_cast<T>(damping[k]) * v_n);
        const double xi = shear[k] + static_cast<double>(v_t) * dt;  // the spring stays double
        const T trial = static_cast<T>(-k_t * xi);
        const T cap = static_cast<T>(mu_g) * f_n;
        const bool sliding = std::abs(trial) > cap;
        const T capped = std::copysign(cap, trial);
        const T f_t = sliding ? capped : trial;
        shear[k] = touching ? (sliding ? -static_cast<double>(capped) / k_t : xi) : 0.0;
        const T fn_on = touching ? f_n : T(0), ft_on = touching ? f_t : T(0);
        fcx[k] = static_cast<double>(fn_on * nx - ft_on * nz);
        fcz[k] = static_cast<double>(fn_on * nz + ft_on * nx);
    }
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    const int grains = argc > 1 ? std::atoi(argv[1]) : 4000;
    const int passes = argc > 2 ? std::atoi(argv[2]) : 2000;
    const int repeats = argc > 3 ? std::atoi(argv[3]) : 7;
    const gouge::Scene scene = gouge::parse_scene(R"({"grains": {"interior": )" + std::to_string(grains) +
                                                  R"(}, "load": {"tau": 3.5e-4}})");
    gouge::World world = gouge::prepare_layer(scene);
    world.run(2000);  // sliding: springs loaded, some contacts at the cap
    const Grains& g = world.grains();
    gouge::NeighbourList list = world.neighbours();
    const int n = list.pairs();
    std::vector<std::int32_t> owner(n);
    for (int i = 0; i < g.size(); ++i)
        for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k) owner[k] = i;
    const gouge::ContactLaw& law = world.law();
    std::vector<double> fx_d(n), fz_d(n), fx_f(n), fz_f(n);
    const std::vector<double> shear0 = list.shear;
    std::vector<double> shear_d = shear0, shear_f = shear0;
    auto run = [&](auto tag, std::vector<double>& shear, std::vector<double>& fx, std::vector<double>& fz) {
        using T = decltype(tag);
        const auto t0 = std::chrono::steady_clock::now();
        for (int p = 0; p < passes; ++p) {
            std::copy(shear0.begin(), shear0.end(), shear.begin());  // the same springs every pass
            pass<T>(n, world.box_length(), world.dt(), law.k_n, law.k_t, law.mu_g, g.x.data(), g.z.data(),
                    g.vx.data(), g.vz.data(), g.omega.data(), g.radius.data(), owner.data(), list.partner.data(),
                    list.damping.data(), shear.data(), fx.data(), fz.data());
        }
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / passes;
    };
    std::vector<double> t_double, t_float;
    for (int r = 0; r < repeats; ++r) {
        t_double.push_back(run(double{}, shear_d, fx_d, fz_d));
        t_float.push_back(run(float{}, shear_f, fx_f, fz_f));
    }
    double worst = 0, scale = 0;
    for (int k = 0; k < n; ++k) scale = std::max(scale, std::hypot(fx_d[k], fz_d[k]));
    for (int k = 0; k < n; ++k) worst = std::max(worst, std::hypot(fx_d[k] - fx_f[k], fz_d[k] - fz_f[k]));
    std::printf("%d grains, %d listed pairs, %d passes x %d repeats (alternated)\n", g.size(), n, passes, repeats);
    std::printf("double: %.2f us a pass; float: %.2f us; float/double %.3f\n", 1e6 * median(t_double),
                1e6 * median(t_float), median(t_float) / median(t_double));
    std::printf("largest force difference: %.2e of the largest pair force\n", worst / scale);
    return 0;
}
