#pragma once
// An XDMF description of the run file's snapshots, written beside it
// (run.h5 -> run.xdmf), so that ParaView (or any XDMF reader) opens the grains,
// their contact forces and the pore-pressure grid without knowing our layout:
// a temporal collection with, per snapshot, grains (points with radius,
// velocities, kind, id), contacts (two-point lines between grains with their
// forces) and, in a wet scene, the pressure grid. Values stay nondimensional;
// every attribute name carries its unit and the domain's Information element
// gives the SI size of each unit.
#include <string>
#include <vector>

#include "core/units.h"

namespace gouge {

struct XdmfSnapshot {
    std::string group;  // e.g. "step_1000" under /snapshots
    long step = 0;
    double time = 0;  // [t0]
    long grains = 0, contacts = 0;
    int nx = 0, nz = 0;                    // pressure grid nodes (0: none)
    double dx = 0, dz = 0, z0 = 0;         // node spacing and bottom-row z [d̄]
};

// Writes `xdmf_path` (through a temporary file and a rename) describing
// `snapshots` in the HDF5 file `h5_name` (a name relative to the XDMF file).
void write_xdmf(const std::string& xdmf_path, const std::string& h5_name,
                const std::vector<XdmfSnapshot>& snapshots, const Units& units);

// run.h5 -> run.xdmf (any extension replaced; none: appended).
std::string xdmf_path_for(const std::string& run_file_path);

}  // namespace gouge
