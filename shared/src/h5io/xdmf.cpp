#include "shared/h5io/xdmf.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "shared/h5io/surface.h"

namespace runout::h5io {

namespace {

/// Shortest text that reads back as the same double (times must match the HDF5 attribute exactly).
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// A DataItem pointing at an HDF5 dataset. Precision is bytes per element.
std::string item(const std::string& dims, const char* number_type, int precision, const std::string& h5,
                 const std::string& dataset) {
  return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + number_type + "\" Precision=\"" +
         std::to_string(precision) + "\" Format=\"HDF\">" + h5 + ":" + dataset + "</DataItem>";
}

std::string attribute(const std::string& name, const char* type, const char* center,
                      const std::string& data) {
  return "<Attribute Name=\"" + name + "\" AttributeType=\"" + type + "\" Center=\"" + center + "\">" + data +
         "</Attribute>";
}

/// XML-escape the few characters a file name could bring in.
std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

}  // namespace

std::string xdmfText(const ResultsFile& r, const std::string& h5_name) {
  const std::string h5 = escape(h5_name);
  const std::string n = std::to_string(r.grains.size());
  const bool poly = r.grains.shape == GrainShape::kSpheroPolyhedron;
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n"
    << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<!-- Index of " << h5 << " (" << kSchemaVersion
    << "), docs/results-format.md. Open in ParaView with the \"XDMF Reader\". -->\n"
    << "<Xdmf Version=\"2.0\">\n <Domain>\n";
  x << "  <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < r.snapshots.size(); ++k) {
    const std::string name = snapshotName(k);
    const std::string g = "/snapshots/" + name;
    x << "   <Grid Name=\"grains_" << name << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << number(r.snapshots[k].t_s) << "\"/>\n"
      << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
      << "\" NodesPerElement=\"1\"/>\n"
      << "    <Geometry GeometryType=\"XYZ\">" << item(n + " 3", "Float", 8, h5, g + "/x") << "</Geometry>\n"
      << "    " << attribute("id", "Scalar", "Node", item(n, "Int", 8, h5, "/grains/id")) << "\n"
      << "    "
      << attribute("radius", "Scalar", "Node",
                   item(n, "Float", 8, h5, poly ? "/grains/bound_radius" : "/grains/radius"))
      << "\n"
      << "    " << attribute("mass", "Scalar", "Node", item(n, "Float", 8, h5, "/grains/mass")) << "\n"
      << "    " << attribute("velocity", "Vector", "Node", item(n + " 3", "Float", 8, h5, g + "/v")) << "\n"
      << "    "
      << attribute("angular_velocity", "Vector", "Node", item(n + " 3", "Float", 8, h5, g + "/omega")) << "\n"
      << "   </Grid>\n";
  }
  x << "  </Grid>\n";
  if (poly) {
    const SurfaceTopology topo = surfaceTopology(r.grains);
    const std::string nt = std::to_string(topo.triangleCount());
    const std::string np = std::to_string(topo.point_grain.size());
    x << "  <Grid Name=\"surfaces\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t k = 0; k < r.snapshots.size(); ++k) {
      const std::string name = snapshotName(k);
      const std::string g = "/snapshots/" + name;
      x << "   <Grid Name=\"surfaces_" << name << "\" GridType=\"Uniform\">\n"
        << "    <Time Value=\"" << number(r.snapshots[k].t_s) << "\"/>\n"
        << "    <Topology TopologyType=\"Triangle\" NumberOfElements=\"" << nt << "\">"
        << item(nt + " 3", "Int", 8, h5, "/grains/surface_triangles") << "</Topology>\n"
        << "    <Geometry GeometryType=\"XYZ\">" << item(np + " 3", "Float", 8, h5, g + "/surface_points")
        << "</Geometry>\n"
        << "    "
        << attribute("grain_id", "Scalar", "Cell", item(nt, "Int", 8, h5, "/grains/surface_triangle_grain"))
        << "\n"
        << "    "
        << attribute("point_grain_id", "Scalar", "Node",
                     item(np, "Int", 8, h5, "/grains/surface_point_grain"))
        << "\n"
        << "   </Grid>\n";
    }
    x << "  </Grid>\n";
  }
  if (r.floor && r.floor->size() > 0) {  // the rough floor: one grid, outside time (it never moves)
    const std::string nf = std::to_string(r.floor->size());
    x << "  <Grid Name=\"floor\" GridType=\"Uniform\">\n"
      << "   <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << nf
      << "\" NodesPerElement=\"1\"/>\n"
      << "   <Geometry GeometryType=\"XYZ\">" << item(nf + " 3", "Float", 8, h5, "/floor/x")
      << "</Geometry>\n"
      << "   " << attribute("radius", "Scalar", "Node", item(nf, "Float", 8, h5, "/floor/radius")) << "\n"
      << "  </Grid>\n";
  }
  x << " </Domain>\n</Xdmf>\n";
  return x.str();
}

Result<bool> writeXdmf(const std::string& path, const ResultsFile& results, const std::string& h5_name) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return Error{ErrorCode::kIo, "cannot write " + tmp, ""};
    f << xdmfText(results, h5_name);
    f.flush();
    if (!f) return Error{ErrorCode::kIo, "write failed: " + tmp, ""};
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return Error{ErrorCode::kIo, "cannot rename " + tmp + " to " + path, ""};
  }
  return true;
}

}  // namespace runout::h5io
