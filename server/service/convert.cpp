#include "service/convert.h"

namespace gouge::service {

void to_proto(const Loads& in, v1::Loads* out) {
    out->set_tau(in.tau);
    out->set_sigma_n(in.sigma_n);
    out->set_p_inj(in.p_inj);
}

void to_proto(const Observables& o, v1::Observables* out) {
    out->set_step(o.step);
    out->set_time(o.time);
    to_proto(Loads{o.sigma_n, o.tau, o.p_inj}, out->mutable_loads());
    out->set_sigma_eff(o.sigma_eff);
    out->set_mu(o.mu);
    out->set_velocity(o.velocity);
    out->set_velocity_z(o.velocity_z);
    out->set_slip(o.slip);
    out->set_dilation(o.dilation);
    out->set_thickness(o.thickness);
    out->set_shear_rate(o.shear_rate);
    out->set_porosity(o.porosity);
    out->set_coordination(o.coordination);
    out->set_coordination_no_rattlers(o.coordination_no_rattlers);
    out->set_rattler_fraction(o.rattler_fraction);
    out->set_kinetic_energy(o.kinetic_energy);
    out->set_wall_contact_fx(o.wall_contact_fx);
    out->set_wall_contact_fz(o.wall_contact_fz);
    out->set_mean_pressure(o.mean_pressure);
    out->set_top_pressure(o.top_pressure);
    out->set_bottom_flux(o.bottom_flux);
    out->set_diffusivity(o.diffusivity);
    out->set_diffusion_time(o.diffusion_time);
    out->set_clamped_porosity_nodes(o.clamped_porosity_nodes);
}

void to_proto(const DepthProfiles& p, v1::DepthProfiles* out) {
    *out->mutable_z() = {p.z.begin(), p.z.end()};
    *out->mutable_velocity_x() = {p.velocity_x.begin(), p.velocity_x.end()};
    *out->mutable_shear_rate() = {p.shear_rate.begin(), p.shear_rate.end()};
    *out->mutable_porosity() = {p.porosity.begin(), p.porosity.end()};
    *out->mutable_pressure() = {p.pressure.begin(), p.pressure.end()};
}

void to_proto(const Units& u, v1::Units* out) {
    out->set_length_m(u.length_m());
    out->set_mass_kg(u.mass_kg());
    out->set_stress_pa(u.stress_pa());
    out->set_time_s(u.time_s());
    out->set_velocity_m_s(u.velocity_m_s());
    out->set_force_n(u.force_n());
    out->set_energy_j(u.energy_j());
    out->set_rho_s_kg_m3(u.rho_s_kg_m3);
}

}  // namespace gouge::service
