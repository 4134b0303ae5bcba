// The vectorised contact pass (contacts.cpp: the law with selects, summed
// row by row) against the contact law applied pair by pair with its own
// branches (contact_law.h), on a sliding layer where contacts form, break and
// slide. The two do the same IEEE operations in the same order; a compiler
// may still contract a product into a fused multiply-add differently in the
// two loops (measured here: 3e-16 of the largest force; the pass reproduces
// the loop it replaced bit for bit in the same build), so they are compared
// to 1e-12 of the largest force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/grains/contacts.h"
#include "core/preparation/packing.h"
#include "core/parallel/thread_pool.h"
#include "test_support.h"

namespace gouge {
namespace {

struct ReferenceCounts {
    int touching = 0, sliding = 0, broken = 0;
};

// The law pair by pair, as the loop over rows was written before it was vectorised.
ReferenceCounts reference_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double l, double dt) {
    ReferenceCounts counts;
    std::fill(g.fx.begin(), g.fx.end(), 0.0);
    std::fill(g.fz.begin(), g.fz.end(), 0.0);
    std::fill(g.torque.begin(), g.torque.end(), 0.0);
    for (int i = 0; i < g.size(); ++i)
        for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k) {
            const int j = list.partner[k];
            const double dx = periodic_dx(g.x[i] - g.x[j], l, 1.0 / l), dz = g.z[i] - g.z[j];
            const double reach = g.radius[i] + g.radius[j];
            const double r2 = dx * dx + dz * dz;
            if (r2 >= reach * reach) {
                counts.broken += list.shear[k] != 0.0;
                list.shear[k] = 0.0;
                continue;
            }
            ++counts.touching;
            const double r = std::sqrt(r2), nx = dx / r, nz = dz / r;
            const double dvx = g.vx[i] - g.vx[j], dvz = g.vz[i] - g.vz[j];
            const double v_n = dvx * nx + dvz * nz;
            const double v_t = -dvx * nz + dvz * nx - (g.radius[i] * g.omega[i] + g.radius[j] * g.omega[j]);
            const double f_n = normal_force(law.k_n, list.damping[k], reach - r, v_n);
            const double f_t = tangential_force(law.k_t, law.mu_g, f_n, v_t, dt, list.shear[k]);
            counts.sliding += std::abs(f_t) >= law.mu_g * f_n && f_n > 0;
            const double fcx = f_n * nx - f_t * nz, fcz = f_n * nz + f_t * nx;
            g.fx[i] += fcx;
            g.fz[i] += fcz;
            g.torque[i] -= g.radius[i] * f_t;
            g.fx[j] -= fcx;
            g.fz[j] -= fcz;
            g.torque[j] -= g.radius[j] * f_t;
        }
    return counts;
}

TEST(ContactPass, MatchesTheLawPairByPairOnASlidingLayer) {
    // tau/sigma_n = 0.45 slides: contacts form, break and reach the Coulomb cap.
    const Scene scene = parse_scene(
        R"({"grains": {"interior": 1200, "seed": 5}, "load": {"sigma_n": 1e-3, "tau_over_sigma_n": 0.45}})");
    World world = prepare_layer(scene);
    world.run(test::sanitizer_build() ? 300 : 3000);
    double worst = 0, scale = 0;
    ReferenceCounts total;
    for (int round = 0; round < 5; ++round) {
        world.run(7);  // several states, some right after a rebuild
        // Drift the copies 20 steps ahead without forces, so that some listed
        // contacts with a spring have broken and others have just formed.
        Grains vectorised = world.grains();
        for (int i = 0; i < vectorised.n_interior; ++i) {
            vectorised.x[i] += 20 * world.dt() * vectorised.vx[i];
            vectorised.z[i] += 20 * world.dt() * vectorised.vz[i];
        }
        Grains reference = vectorised;
        NeighbourList list_v = world.neighbours(), list_r = world.neighbours();
        compute_contact_forces(vectorised, list_v, world.law(), world.box_length(), world.dt());
        const ReferenceCounts c = reference_forces(reference, list_r, world.law(), world.box_length(), world.dt());
        total.touching += c.touching;
        total.sliding += c.sliding;
        total.broken += c.broken;
        for (int i = 0; i < reference.size(); ++i) {
            scale = std::max({scale, std::abs(reference.fx[i]), std::abs(reference.fz[i])});
            worst = std::max({worst, std::abs(vectorised.fx[i] - reference.fx[i]),
                              std::abs(vectorised.fz[i] - reference.fz[i]),
                              std::abs(vectorised.torque[i] - reference.torque[i])});
        }
        for (int k = 0; k < list_r.pairs(); ++k)
            ASSERT_NEAR(list_v.shear[k], list_r.shear[k], 1e-12 * (1 + std::abs(list_r.shear[k]))) << "pair " << k;
    }
    test::report("vectorised - pairwise contact forces, rel. to max", worst / scale, 1e-12);
    std::printf("[ measured ] %d touching, %d at the Coulomb cap, %d broken since the last step\n", total.touching,
                total.sliding, total.broken);
    EXPECT_LE(worst, 1e-12 * scale);
    EXPECT_GT(total.sliding, 0);  // the capped branch is exercised
    EXPECT_GT(total.broken, 0);   // and the forgetting of broken springs
}

}  // namespace
}  // namespace gouge

namespace gouge {
namespace {

// The threaded pass (pass 1 by blocks of rows, each grain gathering its
// forces) against the single-thread pass: the same bits for every grain and
// spring (no tolerance: the gather repeats the serial sum's operations in its
// order, from the ring or from the side column), on 2, 3 and 4 threads, on
// several states of a sliding layer.
TEST(ContactPass, ThreadedPassIsTheSerialPassBitForBit) {
    const Scene scene = parse_scene(
        R"({"grains": {"interior": 1200, "seed": 5}, "load": {"sigma_n": 1e-3, "tau_over_sigma_n": 0.45}})");
    World world = prepare_layer(scene);
    for (int round = 0; round < 4; ++round) {
        world.run(test::sanitizer_build() ? 50 : 400);
        Grains serial = world.grains();
        NeighbourList serial_list = world.neighbours();
        compute_contact_forces(serial, serial_list, world.law(), world.box_length(), world.dt());
        // Rings of 16 chunks (the default: on this layer of ~6 chunks no
        // grain is too far back) and of 1 and 2 (most grains deferred: their
        // listing pairs go through the side column).
        for (int ring_chunks : {16, 2, 1})
            for (int threads : {2, 3, 4}) {
                ThreadPool pool(threads);
                ContactScratch scratch;
                scratch.plan.ring_chunks = ring_chunks;
                Grains threaded = world.grains();
                NeighbourList threaded_list = world.neighbours();
                compute_contact_forces(threaded, threaded_list, world.law(), world.box_length(), world.dt(), pool,
                                       scratch);
                const std::string where = std::to_string(threads) + " threads, ring of " +
                                          std::to_string(ring_chunks) + " chunks";
                EXPECT_EQ(serial.fx, threaded.fx) << where;
                EXPECT_EQ(serial.fz, threaded.fz) << where;
                EXPECT_EQ(serial.torque, threaded.torque) << where;
                EXPECT_EQ(serial_list.shear, threaded_list.shear) << where;
                if (ring_chunks == 1 && round == 0) {
                    std::printf("[ measured ] %s: %zu of %d grains deferred\n", where.c_str(),
                                scratch.plan.deferred_grains.size(), threaded.size());
                }
                if (ring_chunks == 1) {
                    EXPECT_GT(scratch.plan.deferred_grains.size(), threaded.size() / 8u) << where;
                }
            }
    }
}

}  // namespace
}  // namespace gouge
