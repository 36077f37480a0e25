#include "asperity/mesh_formats/mesh_writer.h"

#include <assimp/material.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>

#include <algorithm>
#include <filesystem>
#include <memory>

#include "asperity/util/files.h"

namespace asperity {

const std::vector<MeshFormat>& mesh_formats() {
  static const std::vector<MeshFormat> formats = {
      {".ply", "plyb", "binary PLY"}, {".obj", "objnomtl", "Wavefront OBJ"},
      {".stl", "stlb", "binary STL"}, {".glb", "glb2", "glTF 2 binary"},
      {".3mf", "3mf", "3MF"},
  };
  return formats;
}

const MeshFormat* mesh_format_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  for (const MeshFormat& f : mesh_formats())
    if (ext == f.extension) return &f;
  return nullptr;
}

namespace {

// One output vertex per mesh vertex and distinct corner normal (the mesher gives a corner its
// vertex's normal unless it lies across a sharp feature).
struct Split {
  std::vector<Vec3> positions, normals;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

Split split_at_features(const Mesh& m) {
  Split s;
  s.positions = m.positions;
  s.normals = m.normals;
  s.triangles = m.triangles;
  std::vector<std::vector<std::uint32_t>> copies(m.positions.size());  // extra vertices per vertex
  for (const Mesh::SplitNormal& split : m.split_normals) {
    const std::uint32_t v = m.triangles[split.triangle][split.corner];
    const Vec3 n = split.normal;
    auto same = [&](std::uint32_t w) {
      return s.normals[w].x == n.x && s.normals[w].y == n.y && s.normals[w].z == n.z;
    };
    if (same(v)) continue;
    std::uint32_t chosen = 0;
    bool found = false;
    for (std::uint32_t w : copies[v])
      if (same(w)) chosen = w, found = true;
    if (!found) {
      chosen = std::uint32_t(s.positions.size());
      s.positions.push_back(m.positions[v]);
      s.normals.push_back(n);
      copies[v].push_back(chosen);
    }
    s.triangles[split.triangle][split.corner] = chosen;
  }
  return s;
}

// STL keeps one normal per face, which Assimp averages from the face's vertex normals: each
// face gets vertices of its own carrying its geometric normal (STL shares no vertices anyway).
Split faceted(const Mesh& m) {
  Split s;
  for (const auto& tri : m.triangles) {
    const Vec3 a = m.positions[tri[0]], b = m.positions[tri[1]], c = m.positions[tri[2]];
    const Vec3 n = cross(b - a, c - a);
    const double len = length(n);
    const std::uint32_t first = std::uint32_t(s.positions.size());
    for (Vec3 p : {a, b, c})
      s.positions.push_back(p), s.normals.push_back(len > 0 ? n * (1 / len) : n);
    s.triangles.push_back({first, first + 1, first + 2});
  }
  return s;
}

// The path's format, or a MeshWriteError that lists the known extensions.
const MeshFormat& required_format(const std::string& path) {
  if (const MeshFormat* format = mesh_format_of(path)) return *format;
  std::string known;
  for (const MeshFormat& f : mesh_formats())
    known += std::string(known.empty() ? "" : ", ") + f.extension;
  throw MeshWriteError(path + ": unknown mesh format (the extension must be one of " + known + ")");
}

}  // namespace

MeshFileStats write_mesh(const Mesh& mesh, const std::string& path) {
  const MeshFormat* format = &required_format(path);
  const Split s =
      std::string(format->extension) == ".stl" ? faceted(mesh) : split_at_features(mesh);

  auto scene = std::make_unique<aiScene>();
  // The mesh hangs from a child of the root: Assimp's 3MF exporter writes the root's children.
  scene->mRootNode = new aiNode("asperity");
  aiNode* node = new aiNode("surface");
  node->mParent = scene->mRootNode;
  node->mNumMeshes = 1;
  node->mMeshes = new unsigned[1]{0};
  scene->mRootNode->addChildren(1, &node);
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene->mNumMeshes = 1;
  scene->mMeshes = new aiMesh* [1] { new aiMesh() };
  aiMesh& out = *scene->mMeshes[0];
  out.mName = "surface";
  out.mMaterialIndex = 0;
  out.mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  out.mNumVertices = unsigned(s.positions.size());
  out.mVertices = new aiVector3D[out.mNumVertices];
  out.mNormals = new aiVector3D[out.mNumVertices];
  for (unsigned v = 0; v < out.mNumVertices; ++v) {
    out.mVertices[v] =
        aiVector3D(float(s.positions[v].x), float(s.positions[v].y), float(s.positions[v].z));
    out.mNormals[v] =
        aiVector3D(float(s.normals[v].x), float(s.normals[v].y), float(s.normals[v].z));
  }
  out.mNumFaces = unsigned(s.triangles.size());
  out.mFaces = new aiFace[out.mNumFaces];
  for (unsigned t = 0; t < out.mNumFaces; ++t) {
    aiFace& face = out.mFaces[t];
    face.mNumIndices = 3;
    face.mIndices = new unsigned[3]{s.triangles[t][0], s.triangles[t][1], s.triangles[t][2]};
  }

  write_through_temporary(path, [&](const std::string& temporary) {
    Assimp::Exporter exporter;
    if (exporter.Export(scene.get(), format->assimp_id, temporary) != AI_SUCCESS)
      throw MeshWriteError(path + ": Assimp could not write the " + format->name +
                           " file: " + exporter.GetErrorString());
  });
  MeshFileStats st;
  st.vertices = long(s.positions.size());
  st.triangles = long(s.triangles.size());
  st.bytes = long(std::filesystem::file_size(path));
  return st;
}

MeshExportStats export_mesh(const Field& f, const Box& bounds, const MeshOptions& options,
                            const std::string& path) {
  required_format(path);  // before the work
  check_output_path(path);
  MeshExportStats st;
  const Mesh mesh = mesh_field(f, bounds, options, &st.mesher);
  st.file = write_mesh(mesh, path);
  return st;
}

}  // namespace asperity
