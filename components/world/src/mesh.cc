#include "glocal/world/mesh.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <system_error>

namespace glocal::world {

Eigen::AlignedBox3d TriangleMesh::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3f& v : vertices) box.extend(v.cast<double>());
  return box;
}

void TriangleMesh::Transform(const glocal::Transform& T, double scale) {
  for (Eigen::Vector3f& v : vertices) v = (T * (scale * v.cast<double>())).cast<float>();
}

void TriangleMesh::Append(const TriangleMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const Eigen::Vector3i& t : other.triangles) {
    triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  }
}

Vector3 ClosestPointOnTriangle(const Vector3& p, const Vector3& a, const Vector3& b,
                               const Vector3& c) {
  const Vector3 ab = b - a;
  const Vector3 ac = c - a;
  const Vector3 ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;

  const Vector3 bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + d1 / (d1 - d3) * ab;

  const Vector3 cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + d2 / (d2 - d6) * ac;

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double sum = va + vb + vc;
  // A degenerate (zero-area) triangle falls through all edge regions only by rounding.
  if (!(sum > 0.0)) return a;
  return a + ab * (vb / sum) + ac * (vc / sum);
}

double TriangleMesh::DistanceTo(const Vector3& p) const {
  double best_sq = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3i& t : triangles) {
    const Vector3 q =
        ClosestPointOnTriangle(p, vertices[t[0]].cast<double>(), vertices[t[1]].cast<double>(),
                               vertices[t[2]].cast<double>());
    best_sq = std::min(best_sq, (q - p).squaredNorm());
  }
  return std::sqrt(best_sq);
}

namespace {

void CollectNode(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent,
                 TriangleMesh& out) {
  const aiMatrix4x4 transform = parent * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    const int offset = static_cast<int>(out.vertices.size());
    for (unsigned i = 0; i < mesh.mNumVertices; ++i) {
      const aiVector3D v = transform * mesh.mVertices[i];
      out.vertices.emplace_back(v.x, v.y, v.z);
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines left by the importer
      out.triangles.emplace_back(offset + static_cast<int>(face.mIndices[0]),
                                 offset + static_cast<int>(face.mIndices[1]),
                                 offset + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    CollectNode(scene, *node.mChildren[c], transform, out);
  }
}

}  // namespace

Result<TriangleMesh> LoadMesh(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) {
    return Error{"mesh file '" + file.string() + "' does not exist"};
  }
  if (!std::filesystem::is_regular_file(file, ec)) {
    return Error{"mesh file '" + file.string() + "' is not a regular file"};
  }
  Assimp::Importer importer;
  // Coordinates as stored: the world is z-up and T_W_mesh is the place to rotate a file.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  // Points and lines are dropped below rather than by aiProcess_SortByPType, so that a file
  // holding only those is reported as having no triangles.
  const aiScene* scene =
      importer.ReadFile(file.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  if (scene == nullptr) {
    return Error{"cannot read mesh file '" + file.string() + "': " + importer.GetErrorString()};
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0 || scene->mRootNode == nullptr) {
    return Error{"mesh file '" + file.string() + "' holds no complete scene"};
  }
  TriangleMesh mesh;
  CollectNode(*scene, *scene->mRootNode, aiMatrix4x4(), mesh);
  if (mesh.triangles.empty()) {
    return Error{"mesh file '" + file.string() + "' contains no triangles"};
  }
  return mesh;
}

Status WriteMesh(const TriangleMesh& mesh, const std::filesystem::path& file,
                 const std::string& assimp_format_id) {
  if (mesh.empty()) return Error{"cannot write '" + file.string() + "': the mesh has no triangles"};
  const int n = static_cast<int>(mesh.vertices.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= n) {
      return Error{"cannot write '" + file.string() +
                   "': a triangle refers to a vertex outside [0, " + std::to_string(n) + ")"};
    }
  }
  // aiScene owns and frees everything it points to.
  aiScene scene;
  scene.mRootNode = new aiNode();
  scene.mRootNode->mNumMeshes = 1;
  scene.mRootNode->mMeshes = new unsigned[1]{0};
  scene.mNumMaterials = 1;
  scene.mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene.mNumMeshes = 1;
  scene.mMeshes = new aiMesh* [1] { new aiMesh() };
  aiMesh& out = *scene.mMeshes[0];
  out.mMaterialIndex = 0;
  out.mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  out.mNumVertices = static_cast<unsigned>(mesh.vertices.size());
  out.mVertices = new aiVector3D[out.mNumVertices];
  for (unsigned i = 0; i < out.mNumVertices; ++i) {
    const Eigen::Vector3f& v = mesh.vertices[i];
    out.mVertices[i] = aiVector3D(v.x(), v.y(), v.z());
  }
  out.mNumFaces = static_cast<unsigned>(mesh.triangles.size());
  out.mFaces = new aiFace[out.mNumFaces];
  for (unsigned f = 0; f < out.mNumFaces; ++f) {
    const Eigen::Vector3i& t = mesh.triangles[f];
    aiFace& face = out.mFaces[f];
    face.mNumIndices = 3;
    face.mIndices = new unsigned[3]{static_cast<unsigned>(t[0]), static_cast<unsigned>(t[1]),
                                    static_cast<unsigned>(t[2])};
  }
  Assimp::Exporter exporter;
  if (exporter.Export(&scene, assimp_format_id, file.string()) != aiReturn_SUCCESS) {
    return Error{"cannot write mesh file '" + file.string() + "' as " + assimp_format_id + ": " +
                 exporter.GetErrorString()};
  }
  return Status::Ok();
}

Status WritePly(const TriangleMesh& mesh, const std::filesystem::path& file, bool binary) {
  return WriteMesh(mesh, file, binary ? "plyb" : "ply");
}

}  // namespace glocal::world
