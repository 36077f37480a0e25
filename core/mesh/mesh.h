// A triangle mesh of a surface, and the checks that say whether it can be trusted: closed
// and manifold (every edge in exactly two triangles, in opposite directions; the triangles
// around every vertex one fan), no degenerate triangles, and near the field's zero set with
// normals that agree with its gradient.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "asperity/field/field.h"
#include "asperity/math/vec.h"

namespace asperity {

struct Mesh {
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;  // per vertex: the field's unit gradient there
  // Counter-clockwise seen from outside (the side where the field is positive).
  std::vector<std::array<std::uint32_t, 3>> triangles;
  // The triangle corners shaded with a normal other than their vertex's: at vertices on a
  // sharp edge or corner each side's triangles take the gradient of their own side (Blender's
  // custom split normals). Only those corners are listed, in triangle order (a few percent
  // of them on rough scenes; a dense array of every corner's would be the mesh's largest).
  struct SplitNormal {
    std::uint32_t triangle;
    std::uint32_t corner;  // 0, 1 or 2
    Vec3 normal;
  };
  std::vector<SplitNormal> split_normals;

  // Every corner's normal, three a triangle: the vertex's, or its split normal.
  std::vector<std::array<Vec3, 3>> corner_normals() const;
};

struct MeshTopology {
  long open_edges = 0;             // in one triangle only
  long non_manifold_edges = 0;     // in three or more
  long misoriented_edges = 0;      // two triangles that run it the same way
  long non_manifold_vertices = 0;  // whose triangles form more than one fan
  long degenerate_triangles = 0;   // a repeated vertex or zero area
  long components = 0;             // connected pieces
  long euler_characteristic = 0;   // V − E + F; 2 per closed piece of genus 0
  bool closed_manifold() const {
    return open_edges == 0 && non_manifold_edges == 0 && misoriented_edges == 0 &&
           non_manifold_vertices == 0 && degenerate_triangles == 0;
  }
};

MeshTopology check_topology(const Mesh& mesh);

// How far the mesh lies from the field's surface, measured at every vertex and triangle
// centre: |f|/λ (a lower bound on the distance for a Lipschitz bound λ) and |f|/|∇f| (the
// first Newton step along the gradient, the distance where f is locally linear).
struct MeshAccuracy {
  double vertex_lipschitz_distance = 0, vertex_newton_distance = 0;  // the largest
  double centre_lipschitz_distance = 0, centre_newton_distance = 0;  // the largest
  double worst_vertex_normal_degrees = 0;   // stored normal against the gradient there
  long inward_triangles = 0;                // geometric normal against the gradient at the centre
  double mean_triangle_normal_degrees = 0;  // geometric normal against the gradient, area-weighted
};

MeshAccuracy measure_accuracy(const Mesh& mesh, const Field& f, double lipschitz);

}  // namespace asperity
