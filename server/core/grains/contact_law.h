#pragma once
// The contact law as small pure functions, shared by grain–grain and
// grain–wall-grain contacts (SPEC §2):
//   normal:      F_n = max(0, k_n·delta − c·v_n),  c = gamma_n·sqrt(k_n·m_ij)
//   tangential:  xi += v_t·dt;  F_t = −k_t·xi, capped |F_t| <= mu_g·F_n (xi rescaled)
// delta is the overlap, v_n the normal relative velocity (negative when the
// grains approach), v_t the tangential relative velocity at the contact point.
// In the plane the tangential spring is one scalar per contact.
#include <algorithm>
#include <cmath>

namespace gouge {

struct ContactLaw {
    double k_n = 1.0;
    double k_t = 0.5;
    double gamma_n = 0.5;
    double mu_g = 0.5;
};

// Normal force magnitude (never attractive).
inline double normal_force(double k_n, double damping, double overlap, double v_n) {
    return std::max(0.0, k_n * overlap - damping * v_n);
}

// Advances the tangential spring `xi` by v_t·dt and returns the tangential
// force along t; on sliding, xi is set to the length that gives the Coulomb cap.
inline double tangential_force(double k_t, double mu_g, double f_n, double v_t, double dt, double& xi) {
    xi += v_t * dt;
    const double trial = -k_t * xi;
    const double cap = mu_g * f_n;
    if (std::abs(trial) <= cap) return trial;
    const double capped = std::copysign(cap, trial);
    xi = k_t > 0 ? -capped / k_t : 0.0;
    return capped;
}

// Duration of a binary collision of reduced mass m_ij under this law: from
// first touch to the instant k_n·delta − c·v_n returns to zero and the grains
// part (before the overlap itself closes; docs/contact-law.md), for
// gamma_n < 2. With zeta = gamma_n/2 and w_d = w0·sqrt(1 − zeta²):
// t_c = (pi − atan2(2·zeta·sqrt(1 − zeta²), 1 − 2·zeta²)) / w_d.
inline double binary_contact_time(double k_n, double gamma_n, double m_ij) {
    const double zeta = 0.5 * gamma_n;
    const double root = std::sqrt(1.0 - zeta * zeta);
    const double w_d = std::sqrt(k_n / m_ij) * root;
    return (M_PI - std::atan2(2.0 * zeta * root, 1.0 - 2.0 * zeta * zeta)) / w_d;
}

// Damping coefficient of a pair with reduced mass m_ij.
inline double pair_damping(const ContactLaw& law, double m_ij) {
    return law.gamma_n * std::sqrt(law.k_n * m_ij);
}

}  // namespace gouge
