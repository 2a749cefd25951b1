// The XDMF index of a results file (results.xdmf beside results.h5), so ParaView opens the grains: light
// XML that points into the HDF5 datasets (docs/results-format.md, "ParaView"). Written for ParaView's
// "XDMF Reader" (the XDMF 2 reader, `XDMFReader` in pvpython), which Debian's ParaView 5.11 reads
// (design/notes/service.md 3.2).
#pragma once

#include <string>

#include "shared/base/status.h"
#include "shared/h5io/results.h"

namespace runout::h5io {

/// The XDMF text for `results`, whose HDF5 file is `h5_name` (a name relative to the XDMF file's folder,
/// normally "results.h5"). One Domain with:
///  - Grid "grains": a temporal collection, one Uniform grid per snapshot: N points (Polyvertex topology,
///    XYZ geometry /snapshots/NNNN/x) with node attributes id, radius (/grains/radius for spheres,
///    /grains/bound_radius for polyhedra), mass, velocity and angular_velocity (Vector);
///  - Grid "surfaces" (sphero-polyhedra only): a temporal collection over the same times, the fixed
///    triangles /grains/surface_triangles on the moving points /snapshots/NNNN/surface_points, with the
///    cell attribute grain_id and the node attribute point_grain_id.
///  - Grid "floor" (a rough floor only): one Uniform grid of F points (/floor/x) with the node attribute
///    radius, outside the temporal collections because the fixed layer never moves.
/// No snapshot gives an empty collection.
std::string xdmfText(const ResultsFile& results, const std::string& h5_name);

/// Write xdmfText to `path` through a temporary name and a rename.
Result<bool> writeXdmf(const std::string& path, const ResultsFile& results, const std::string& h5_name);

}  // namespace runout::h5io
