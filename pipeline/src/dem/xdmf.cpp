// The XDMF index of dem.h5 (xdmf.hpp).
#include "xdmf.hpp"

#include <cstdio>

namespace selfcharge::pipeline {

std::string xdmf_text(const std::string& h5name, const std::vector<double>& frame_t_s, std::size_t n,
                      XdmfSlices form) {
  const std::size_t nf = frame_t_s.size();
  const std::string nn = std::to_string(n), nfs = std::to_string(nf);
  std::string x =
      "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n <Domain>\n"
      "  <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  // Frame k of a [frames][n][comps] dataset (comps = 0: [frames][n]).
  auto slice = [&](std::size_t k, std::size_t comps, const std::string& ds) {
    const std::string ks = std::to_string(k);
    if (form == XdmfSlices::HyperSlab) {
      const std::string cc = std::to_string(comps);
      const std::string one = comps == 0 ? nn : nn + " " + cc;  // the slice's dimensions
      const std::string rank = comps == 0 ? "2" : "3";
      const std::string sel = comps == 0 ? ks + " 0 1 1 1 " + nn : ks + " 0 0 1 1 1 1 " + nn + " " + cc;
      return "      <DataItem ItemType=\"HyperSlab\" Dimensions=\"" + one + "\" Type=\"HyperSlab\">\n" +
             "        <DataItem Dimensions=\"3 " + rank + "\" Format=\"XML\">" + sel + "</DataItem>\n" +
             "        <DataItem Dimensions=\"" + nfs + " " + one +
             "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5name + ":" + ds + "</DataItem>\n" +
             "      </DataItem>\n";
    }
    if (comps == 0)
      return "      <DataItem Dimensions=\"" + nn + "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" +
             h5name + ":" + ds + "|" + ks + " 0:1 1:1 " + nn + ":" + nfs + " " + nn + "</DataItem>\n";
    const std::string cc = std::to_string(comps);
    return "      <DataItem Dimensions=\"" + nn + " " + cc +
           "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5name + ":" + ds + "|" + ks +
           " 0 0:1 1 1:1 " + nn + " " + cc + ":" + nfs + " " + nn + " " + cc + "</DataItem>\n";
  };
  auto attribute = [&](const char* name, const char* type, const std::string& item) {
    return std::string("    <Attribute Name=\"") + name + "\" AttributeType=\"" + type +
           "\" Center=\"Node\">\n" + item + "    </Attribute>\n";
  };
  char tbuf[64];
  for (std::size_t k = 0; k < nf; ++k) {
    std::snprintf(tbuf, sizeof tbuf, "%.9g", frame_t_s[k]);
    x += "   <Grid Name=\"frame" + std::to_string(k) + "\" GridType=\"Uniform\">\n";
    x += "    <Time Value=\"" + std::string(tbuf) + "\"/>\n";
    x += "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + nn +
         "\" NodesPerElement=\"1\"/>\n";
    x += "    <Geometry GeometryType=\"XYZ\">\n" + slice(k, 3, "/particles/all/position/value") +
         "    </Geometry>\n";
    x += attribute("radius_m", "Scalar",
                   "      <DataItem Dimensions=\"" + nn +
                       "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5name +
                       ":/particles/all/radius</DataItem>\n");
    x += attribute("velocity_m_s", "Vector", slice(k, 3, "/particles/all/velocity/value"));
    x += attribute("angular_velocity_rad_s", "Vector", slice(k, 3, "/particles/all/angular_velocity/value"));
    x += attribute("net_charge_C", "Scalar", slice(k, 0, "/particles/all/charge/value"));
    x += attribute("polarisation_Cm", "Vector", slice(k, 3, "/particles/all/polarisation/value"));
    x += "   </Grid>\n";
  }
  x += "  </Grid>\n </Domain>\n</Xdmf>\n";
  return x;
}

}  // namespace selfcharge::pipeline
