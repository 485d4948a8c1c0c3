#pragma once
// The XDMF index of dem.h5 for ParaView and VisIt (xdmf.cpp).
#include <cstddef>
#include <string>
#include <vector>

namespace selfcharge::pipeline {

// XDMF (plain XML) for ParaView: one temporal collection of Polyvertex
// grids, one per H5MD frame. Each frame selects its slice of the 3-D H5MD
// datasets. ParaView 5.11's two reader families each read only one way of
// saying so (checked with pvbatch on the same data; the other shows no
// points):
// - `Xdmf3Syntax`: the HDF path subset syntax of the Xdmf3 readers,
//   "file.h5:/path|start:stride:count:dims" (each a list over the
//   dimensions) -> dem.xdmf, for "Xdmf3 Reader S/T";
// - `HyperSlab`: a HyperSlab DataItem (XDMF 2: a 3 × rank XML item of
//   start, stride, count, then the whole HDF dataset) -> dem_xdmf2.xmf, for
//   the legacy "XDMF Reader" (and VisIt's).
// Then a Glyph filter: Sphere, Scale Array = radius_m, Scale Factor 2
// (ParaView's sphere glyph has radius 0.5). See docs/dem.md.
enum class XdmfSlices { Xdmf3Syntax, HyperSlab };
std::string xdmf_text(const std::string& h5name, const std::vector<double>& frame_t_s, std::size_t n,
                      XdmfSlices form);

}  // namespace selfcharge::pipeline
