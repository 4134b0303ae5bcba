#include "io/xdmf.h"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace gouge {

namespace {
std::string number(double x) {
    std::ostringstream out;
    out.precision(17);
    out << x;
    return out.str();
}

// An HDF5 dataset reference: "run.h5:/snapshots/step_10/x".
std::string hdf(const std::string& h5, const std::string& group, const std::string& name,
                const std::string& dims, const char* type = "Float", int precision = 8) {
    return "<DataItem Format=\"HDF\" NumberType=\"" + std::string(type) + "\" Precision=\"" +
           std::to_string(precision) + "\" Dimensions=\"" + dims + "\">" + h5 + ":/snapshots/" +
           group + "/" + name + "</DataItem>";
}

// Points (x, z) of the grains, as XY pairs joined from the two columns.
std::string geometry(const std::string& h5, const XdmfSnapshot& s) {
    const std::string n = std::to_string(s.grains);
    return "<Geometry GeometryType=\"XY\"><DataItem ItemType=\"Function\" Function=\"JOIN($0, $1)\" "
           "Dimensions=\"" + n + " 2\">" + hdf(h5, s.group, "x", n) + hdf(h5, s.group, "z", n) +
           "</DataItem></Geometry>\n";
}

std::string attribute(const std::string& label, const std::string& center, const std::string& item) {
    return "<Attribute Name=\"" + label + "\" AttributeType=\"Scalar\" Center=\"" + center + "\">" +
           item + "</Attribute>\n";
}
}  // namespace

std::string xdmf_path_for(const std::string& run_file_path) {
    const auto slash = run_file_path.find_last_of('/');
    const auto dot = run_file_path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
        return run_file_path + ".xdmf";
    return run_file_path.substr(0, dot) + ".xdmf";
}

void write_xdmf(const std::string& xdmf_path, const std::string& h5,
                const std::vector<XdmfSnapshot>& snapshots, const Units& u) {
    std::ostringstream x;
    x << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
         "<Xdmf Version=\"3.0\">\n<Domain>\n"
      << "<Information Name=\"units\" Value=\"nondimensional; SI size: d̄ = " << number(u.length_m())
      << " m, t0 = " << number(u.time_s()) << " s, E = " << number(u.stress_pa())
      << " Pa, d̄/t0 = " << number(u.velocity_m_s()) << " m/s, E·d̄² = " << number(u.force_n())
      << " N\"/>\n"
      << "<Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const XdmfSnapshot& s : snapshots) {
        const std::string n = std::to_string(s.grains), m = std::to_string(s.contacts);
        x << "<Grid Name=\"" << s.group << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
          << "<Time Value=\"" << number(s.time) << "\"/>\n"
          << "<Grid Name=\"grains\" GridType=\"Uniform\">\n"
          << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
          << "\" NodesPerElement=\"1\"/>\n"
          << geometry(h5, s);
        for (const auto& [name, label] :
             {std::pair<const char*, const char*>{"radius", "radius [d̄]"},
              {"vx", "vx [d̄/t0]"}, {"vz", "vz [d̄/t0]"}, {"theta", "theta [rad]"},
              {"omega", "omega [rad/t0]"}})
            x << attribute(label, "Node", hdf(h5, s.group, name, n));
        x << attribute("kind (0 interior, 1 bottom wall, 2 top wall)", "Node",
                       hdf(h5, s.group, "kind", n, "Int", 4))
          << attribute("id", "Node", hdf(h5, s.group, "id", n, "Int", 4)) << "</Grid>\n";
        x << "<Grid Name=\"contacts\" GridType=\"Uniform\">\n"
          << "<Topology TopologyType=\"Polyline\" NumberOfElements=\"" << m
          << "\" NodesPerElement=\"2\">" << hdf(h5, s.group, "contacts", m + " 2", "Int", 4)
          << "</Topology>\n"
          << geometry(h5, s)
          << attribute("normal force [E·d̄²]", "Cell", hdf(h5, s.group, "contact_normal_force", m))
          << attribute("tangential force [E·d̄²]", "Cell",
                       hdf(h5, s.group, "contact_tangential_force", m))
          << "</Grid>\n";
        if (s.nx > 0 && s.nz > 0) {
            const std::string dims = std::to_string(s.nz) + " " + std::to_string(s.nx);
            // XDMF lists co-rectilinear origins and spacings slowest axis first: (z, x).
            x << "<Grid Name=\"pressure\" GridType=\"Uniform\">\n"
              << "<Topology TopologyType=\"2DCoRectMesh\" Dimensions=\"" << dims << "\"/>\n"
              << "<Geometry GeometryType=\"ORIGIN_DXDY\">"
              << "<DataItem Format=\"XML\" Dimensions=\"2\">" << number(s.z0) << " 0</DataItem>"
              << "<DataItem Format=\"XML\" Dimensions=\"2\">" << number(s.dz) << " " << number(s.dx)
              << "</DataItem></Geometry>\n"
              << attribute("excess pore pressure [E]", "Node", hdf(h5, s.group, "pressure", dims))
              << "</Grid>\n";
        }
        x << "</Grid>\n";
    }
    x << "</Grid>\n</Domain>\n</Xdmf>\n";
    const std::string tmp = xdmf_path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::trunc);
        out << x.str();
        out.flush();  // a full disk shows here, not in the destructor
        if (!out) {
            out.close();
            std::remove(tmp.c_str());
            throw std::runtime_error("cannot write " + tmp);
        }
    }
    if (std::rename(tmp.c_str(), xdmf_path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw std::runtime_error("cannot rename " + tmp + " to " + xdmf_path);
    }
}

}  // namespace gouge
