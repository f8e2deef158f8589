// The assimp adapter: the only file that includes assimp. Reads a model file into our
// TriangleMesh (metres, object coordinates).
#include <bisector/pipeline/object_model.h>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <filesystem>

namespace bisector::pipeline {

Result<TriangleMesh> load_mesh(const std::string& path, double scale) {
  if (path.empty()) return Error{"no object mesh given", path, {}, {}};
  if (!std::filesystem::exists(path)) return Error{"object mesh file not found", path, {}, {}};
  if (!(scale > 0.0) || !std::isfinite(scale))
    return Error{"mesh scale must be a positive number", path, {}, {}};
  Assimp::Importer importer;
  // PreTransformVertices applies the node hierarchy, so multi-part files come out assembled.
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    return Error{std::string("cannot read mesh: ") + importer.GetErrorString(), path, {}, {}};
  TriangleMesh mesh;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    const int base = static_cast<int>(mesh.vertices.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      mesh.vertices.emplace_back(scale * p.x, scale * p.y, scale * p.z);
      if (!mesh.vertices.back().allFinite())
        return Error{"mesh has a non-finite vertex (mesh " + std::to_string(m) + ", vertex " +
                         std::to_string(v) + ")",
                     path, {}, {}};
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no area
      mesh.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]),
                                  base + static_cast<int>(face.mIndices[1]),
                                  base + static_cast<int>(face.mIndices[2]));
    }
  }
  if (mesh.triangles.empty()) return Error{"mesh has no triangles", path, {}, {}};
  if (!(mesh.area() > 0.0)) return Error{"mesh has zero area", path, {}, {}};
  return mesh;
}

}  // namespace bisector::pipeline
