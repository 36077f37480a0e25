// Meshes to files through Assimp: binary PLY, OBJ (no material file), binary STL, glTF 2
// binary (.glb) and 3MF, chosen by the path's extension. Vertices on a sharp feature are
// split where their triangles' corner normals differ, since these formats keep one normal
// per vertex (STL keeps one per face).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "asperity/mesh/dual_contour.h"
#include "asperity/mesh/mesh.h"

namespace asperity {

// The extensions write_mesh understands, with their Assimp exporters.
struct MeshFormat {
  const char* extension;  // ".ply"
  const char* assimp_id;  // "plyb"
  const char* name;       // "binary PLY"
};
const std::vector<MeshFormat>& mesh_formats();
// The format for a path, or nullptr.
const MeshFormat* mesh_format_of(const std::string& path);

class MeshWriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct MeshFileStats {
  long vertices = 0, triangles = 0;  // as written (after splitting)
  long bytes = 0;
};

// Writes `path` through a temporary renamed into place. Throws MeshWriteError for an unknown
// extension or when Assimp fails, naming the path.
MeshFileStats write_mesh(const Mesh& mesh, const std::string& path);

struct MeshExportStats {
  MeshStats mesher;
  MeshFileStats file;
};

// The field's surface meshed (mesh_field) and written to `path` (write_mesh).
MeshExportStats export_mesh(const Field& f, const Box& bounds, const MeshOptions& options,
                            const std::string& path);

}  // namespace asperity
