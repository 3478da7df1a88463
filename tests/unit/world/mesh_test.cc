#include "glocal/world/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>

#include "glocal/common/random.h"
#include "glocal/world/generators.h"
#include "test_util.h"

namespace glocal::world {
namespace {

using testing::CanonicalTriangles;
using testing::MaxTriangleDifference;
using testing::OneTriangle;
using testing::Sample;
using testing::TempFile;

void WriteText(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
}

TEST(TriangleMeshTest, BoundsAppendTransform) {
  TriangleMesh m = OneTriangle();
  TriangleMesh other = OneTriangle();
  other.Transform(Transform(Eigen::Translation3d(0, 0, 5)));
  m.Append(other);
  ASSERT_EQ(m.triangles.size(), 2u);
  ASSERT_EQ(m.vertices.size(), 6u);
  EXPECT_EQ(m.triangles[1], Eigen::Vector3i(3, 4, 5));
  const Eigen::AlignedBox3d b = m.Bounds();
  EXPECT_TRUE(b.min().isApprox(Vector3(0, 0, 0)));
  EXPECT_TRUE(b.max().isApprox(Vector3(1, 1, 5)));

  // Scale first, then the rigid transform.
  TriangleMesh t = OneTriangle();
  const Transform T = MakeTransform(Vector3(1, 2, 3), YawRotation(std::numbers::pi / 2));
  t.Transform(T, 2.0);
  EXPECT_TRUE(t.vertices[1].cast<double>().isApprox(Vector3(1, 4, 3), 1e-6));
  EXPECT_TRUE(t.vertices[2].cast<double>().isApprox(Vector3(-1, 2, 3), 1e-6));
  EXPECT_TRUE(TriangleMesh().Bounds().isEmpty());
}

TEST(TriangleMeshTest, DistanceToHandValues) {
  const TriangleMesh m = OneTriangle();
  EXPECT_NEAR(m.DistanceTo(Vector3(0.25, 0.25, 2.0)), 2.0, 1e-12);             // above the face
  EXPECT_NEAR(m.DistanceTo(Vector3(0.25, 0.25, 0.0)), 0.0, 1e-12);             // on the face
  EXPECT_NEAR(m.DistanceTo(Vector3(-1, -1, 0)), std::sqrt(2.0), 1e-12);        // vertex a region
  EXPECT_NEAR(m.DistanceTo(Vector3(3, -4, 0)), std::sqrt(4.0 + 16.0), 1e-12);  // vertex b
  EXPECT_NEAR(m.DistanceTo(Vector3(0.5, -1, 1)), std::sqrt(2.0), 1e-12);       // edge ab
  EXPECT_NEAR(m.DistanceTo(Vector3(-2, 0.5, 0)), 2.0, 1e-12);                  // edge ac
  EXPECT_NEAR(m.DistanceTo(Vector3(1, 1, 0)), std::sqrt(0.5), 1e-12);          // edge bc
  EXPECT_NEAR(m.DistanceTo(Vector3(0, 3, 0)), 2.0, 1e-12);                     // vertex c
  EXPECT_EQ(TriangleMesh().DistanceTo(Vector3::Zero()), std::numeric_limits<double>::infinity());
}

TEST(TriangleMeshTest, ClosestPointIsNoFartherThanAnySampledPoint) {
  Rng rng(3, "test/closest");
  for (int trial = 0; trial < 50; ++trial) {
    Vector3 v[3];
    for (Vector3& c : v) c = Vector3(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-2, 2));
    const Vector3 p(rng.Uniform(-4, 4), rng.Uniform(-4, 4), rng.Uniform(-4, 4));
    const Vector3 q = ClosestPointOnTriangle(p, v[0], v[1], v[2]);
    const double exact = (q - p).norm();
    double sampled = std::numeric_limits<double>::infinity();
    constexpr int kSteps = 200;
    for (int i = 0; i <= kSteps; ++i) {
      for (int j = 0; i + j <= kSteps; ++j) {
        const double a = static_cast<double>(i) / kSteps;
        const double b = static_cast<double>(j) / kSteps;
        sampled = std::min(sampled, (v[0] + a * (v[1] - v[0]) + b * (v[2] - v[0]) - p).norm());
      }
    }
    EXPECT_LE(exact, sampled + 1e-12);
    EXPECT_GE(exact, sampled - 0.05);  // the sampling grid is ~0.03 m at most
  }
}

class RoundTripTest : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(RoundTripTest, WritesAndReadsBackTheSameTriangles) {
  const auto& [format, suffix] = GetParam();
  const TriangleMesh mesh = Sample();
  TempFile file(suffix);
  const Status written = WriteMesh(mesh, file.path(), format);
  ASSERT_TRUE(written.ok()) << written.reason();
  Result<TriangleMesh> back = LoadMesh(file.path());
  ASSERT_TRUE(back.ok()) << back.reason();
  ASSERT_EQ(back->triangles.size(), mesh.triangles.size());
  const auto expected = CanonicalTriangles(mesh);
  const auto actual = CanonicalTriangles(*back);
  EXPECT_LE(MaxTriangleDifference(expected, actual), 1e-6) << format;
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTripTest,
                         ::testing::Values(std::make_pair("plyb", "_b.ply"),
                                           std::make_pair("ply", "_a.ply"),
                                           std::make_pair("stlb", "_b.stl"),
                                           std::make_pair("stl", "_a.stl"),
                                           std::make_pair("objnomtl", ".obj")));

TEST(MeshIoTest, WritePlyBinaryAndAscii) {
  const TriangleMesh mesh = Sample();
  for (bool binary : {true, false}) {
    TempFile file(binary ? "_b.ply" : "_a.ply");
    ASSERT_TRUE(WritePly(mesh, file.path(), binary).ok());
    std::ifstream in(file.path(), std::ios::binary);
    std::string header(200, '\0');
    in.read(header.data(), static_cast<std::streamsize>(header.size()));
    EXPECT_NE(header.find(binary ? "binary_little_endian" : "format ascii"), std::string::npos);
    Result<TriangleMesh> back = LoadMesh(file.path());
    ASSERT_TRUE(back.ok()) << back.reason();
    EXPECT_LE(MaxTriangleDifference(CanonicalTriangles(mesh), CanonicalTriangles(*back)), 1e-6);
  }
}

TEST(MeshIoTest, NodeTransformsAreAppliedAndInstancesMerged) {
  // Two instances of one triangle under translated nodes, one of them nested; z-up kept.
  TempFile file(".dae");
  WriteText(file.path(), R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="tri"><mesh>
    <source id="pos"><float_array id="pos-array" count="9">0 0 0 1 0 0 0 1 0</float_array>
      <technique_common><accessor source="#pos-array" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="vtx"><input semantic="POSITION" source="#pos"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#vtx" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="scene">
    <node id="a"><translate>10 0 0</translate><instance_geometry url="#tri"/></node>
    <node id="b"><translate>0 20 0</translate>
      <node id="c"><translate>0 0 5</translate><instance_geometry url="#tri"/></node></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)");
  Result<TriangleMesh> mesh = LoadMesh(file.path());
  ASSERT_TRUE(mesh.ok()) << mesh.reason();
  ASSERT_EQ(mesh->triangles.size(), 2u);
  const Eigen::AlignedBox3d b = mesh->Bounds();
  EXPECT_TRUE(b.min().isApprox(Vector3(0, 0, 0)));
  EXPECT_TRUE(b.max().isApprox(Vector3(11, 21, 5)));
  EXPECT_NEAR(mesh->DistanceTo(Vector3(10.25, 0.25, 0)), 0.0, 1e-6);
  EXPECT_NEAR(mesh->DistanceTo(Vector3(0.25, 20.25, 5)), 0.0, 1e-6);
}

TEST(MeshIoTest, PolygonsAreTriangulatedAndLinesDropped) {
  TempFile file(".obj");
  WriteText(file.path(), "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nl 1 3\n");
  Result<TriangleMesh> mesh = LoadMesh(file.path());
  ASSERT_TRUE(mesh.ok()) << mesh.reason();
  EXPECT_EQ(mesh->triangles.size(), 2u);
}

TEST(MeshIoTest, MissingFileNamesThePath) {
  const std::string path = "/nonexistent/dir/world_mesh.ply";
  Result<TriangleMesh> mesh = LoadMesh(path);
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.reason().find(path), std::string::npos) << mesh.reason();
  EXPECT_NE(mesh.reason().find("does not exist"), std::string::npos) << mesh.reason();
}

TEST(MeshIoTest, GarbageFilesNameThePath) {
  Rng rng(5, "test/garbage");
  std::string bytes(3000, '\0');
  for (char& c : bytes) c = static_cast<char>(rng.NextU64() & 0xff);
  for (const char* suffix : {".ply", ".stl", ".xyz"}) {
    TempFile file(suffix);
    WriteText(file.path(), bytes);
    Result<TriangleMesh> mesh = LoadMesh(file.path());
    ASSERT_FALSE(mesh.ok()) << suffix;
    EXPECT_NE(mesh.reason().find(file.str()), std::string::npos) << mesh.reason();
  }
}

TEST(MeshIoTest, FilesWithoutTrianglesAreRejected) {
  TempFile points(".ply");
  WriteText(points.path(),
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  TempFile lines(".obj");
  WriteText(lines.path(), "v 0 0 0\nv 1 0 0\nl 1 2\n");
  for (const TempFile* f : {&points, &lines}) {
    Result<TriangleMesh> mesh = LoadMesh(f->path());
    ASSERT_FALSE(mesh.ok());
    EXPECT_NE(mesh.reason().find(f->str()), std::string::npos) << mesh.reason();
    EXPECT_NE(mesh.reason().find("no triangles"), std::string::npos) << mesh.reason();
  }
}

TEST(MeshIoTest, WriteErrorsNameThePath) {
  const std::string path = "/nonexistent/dir/out.ply";
  const Status s = WritePly(Sample(), path);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.reason().find(path), std::string::npos) << s.reason();
  TempFile file(".ply");
  const Status empty = WritePly(TriangleMesh(), file.path());
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.reason().find("no triangles"), std::string::npos) << empty.reason();
}

}  // namespace
}  // namespace glocal::world
