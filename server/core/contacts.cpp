#include "core/contacts.h"

#include <algorithm>
#include <cmath>

namespace gouge {

void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt) {
    const int n = g.size();
    std::fill(g.fx.begin(), g.fx.end(), 0.0);
    std::fill(g.fz.begin(), g.fz.end(), 0.0);
    std::fill(g.torque.begin(), g.torque.end(), 0.0);

    const double inv_l = 1.0 / box_length;
    const double* __restrict x = g.x.data();
    const double* __restrict z = g.z.data();
    const double* __restrict vx = g.vx.data();
    const double* __restrict vz = g.vz.data();
    const double* __restrict omega = g.omega.data();
    const double* __restrict radius = g.radius.data();
    double* __restrict fx = g.fx.data();
    double* __restrict fz = g.fz.data();
    double* __restrict torque = g.torque.data();
    const std::int32_t* __restrict partner = list.partner.data();
    const std::int32_t* __restrict row_start = list.row_start.data();
    const double* __restrict damping = list.damping.data();
    double* __restrict shear = list.shear.data();

    for (int i = 0; i < n; ++i) {
        const double xi = x[i], zi = z[i], ri = radius[i];
        const double vxi = vx[i], vzi = vz[i], wi = omega[i];
        double fxi = 0.0, fzi = 0.0, ti = 0.0;
        for (int k = row_start[i]; k < row_start[i + 1]; ++k) {
            const int j = partner[k];
            const double dx = periodic_dx(xi - x[j], box_length, inv_l);
            const double dz = zi - z[j];
            const double reach = ri + radius[j];
            const double r2 = dx * dx + dz * dz;
            if (r2 >= reach * reach) {
                shear[k] = 0.0;  // the contact is broken: its spring is forgotten
                continue;
            }
            // Unit normal from j to i and tangent t = (-nz, nx).
            const double r = std::sqrt(r2);
            const double inv_r = 1.0 / r;
            const double nx = dx * inv_r, nz = dz * inv_r;
            const double overlap = reach - r;
            // Relative velocity of i's contact point with respect to j's.
            const double dvx = vxi - vx[j], dvz = vzi - vz[j];
            const double v_n = dvx * nx + dvz * nz;
            const double v_t = -dvx * nz + dvz * nx - (ri * wi + radius[j] * omega[j]);
            const double f_n = normal_force(law.k_n, damping[k], overlap, v_n);
            double xi_spring = shear[k];
            const double f_t = tangential_force(law.k_t, law.mu_g, f_n, v_t, dt, xi_spring);
            shear[k] = xi_spring;
            const double fcx = f_n * nx - f_t * nz;
            const double fcz = f_n * nz + f_t * nx;
            fxi += fcx;
            fzi += fcz;
            ti -= ri * f_t;
            fx[j] -= fcx;
            fz[j] -= fcz;
            torque[j] -= radius[j] * f_t;
        }
        fx[i] += fxi;
        fz[i] += fzi;
        torque[i] += ti;
    }
}

std::vector<ContactForce> contact_forces(const Grains& g, const NeighbourList& list, const ContactLaw& law,
                                         double box_length) {
    std::vector<ContactForce> out;
    const double inv_l = 1.0 / box_length;
    for (int i = 0; i < g.size(); ++i)
        for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k) {
            const int j = list.partner[k];
            const double dx = periodic_dx(g.x[i] - g.x[j], box_length, inv_l), dz = g.z[i] - g.z[j];
            const double reach = g.radius[i] + g.radius[j];
            const double r2 = dx * dx + dz * dz;
            if (r2 >= reach * reach) continue;
            const double r = std::sqrt(r2);
            const double nx = dx / r, nz = dz / r;
            const double v_n = (g.vx[i] - g.vx[j]) * nx + (g.vz[i] - g.vz[j]) * nz;
            out.push_back({g.id[i], g.id[j], normal_force(law.k_n, list.damping[k], reach - r, v_n),
                           -law.k_t * list.shear[k]});
        }
    return out;
}

std::vector<int> contacts_per_grain(const Grains& g, const NeighbourList& list, double box_length) {
    std::vector<int> count(g.size(), 0);
    const double inv_l = 1.0 / box_length;
    for (int i = 0; i < g.size(); ++i)
        for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k) {
            const int j = list.partner[k];
            const double dx = periodic_dx(g.x[i] - g.x[j], box_length, inv_l);
            const double dz = g.z[i] - g.z[j];
            const double reach = g.radius[i] + g.radius[j];
            if (dx * dx + dz * dz < reach * reach) {
                ++count[i];
                ++count[j];
            }
        }
    return count;
}

}  // namespace gouge
