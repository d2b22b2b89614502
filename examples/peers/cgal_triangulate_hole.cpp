// CGAL's triangulate_hole alone (no refinement, no fairing) on every border of a mesh,
// with or without its Delaunay search space: compares fair's dynamic program with CGAL's
// (docs/holes.md, ninth round). Build as ../shared/peers/cgal/build.sh does:
//   g++ -std=c++17 -O2 -I/usr/include/eigen3 cgal_triangulate_hole.cpp -o tri -lgmp -lmpfr
// Usage: tri IN.obj OUT.obj DELAUNAY(0|1)
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/IO/OBJ.h>
#include <fstream>
#include <iostream>
typedef CGAL::Exact_predicates_inexact_constructions_kernel K;
typedef CGAL::Surface_mesh<K::Point_3> Mesh;
namespace PMP = CGAL::Polygon_mesh_processing;
int main(int argc, char** argv) {
  Mesh m; if(!CGAL::IO::read_OBJ(argv[1], m)) { std::cerr << "read fail\n"; return 1; }
  bool del = std::string(argv[3]) == "1";
  std::vector<Mesh::Halfedge_index> borders;
  PMP::extract_boundary_cycles(m, std::back_inserter(borders));
  for (auto h : borders) {
    std::vector<Mesh::Face_index> f;
    PMP::triangulate_hole(m, h, std::back_inserter(f), CGAL::parameters::use_delaunay_triangulation(del));
  }
  std::ofstream out(argv[2]); out.precision(17);
  for (auto v : m.vertices()) out << "v " << m.point(v) << "\n";
  for (auto f : m.faces()) { out << "f"; for (auto v : vertices_around_face(m.halfedge(f), m)) out << " " << (v.idx()+1); out << "\n"; }
}
