#include "pipeline/model.h"

#include <cmath>

#include <gtest/gtest.h>

#include "pipeline/check_model.h"

using namespace mepack;

TEST(Model, InverseOfRigidTransformComposesToIdentity) {
  // 90 degrees about Y, then a translation.
  Transform t = {0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 0, 3, -2, 5, 1};
  Transform inv;
  ASSERT_TRUE(invert(t, inv));
  EXPECT_TRUE(isIdentity(multiply(t, inv), 1e-12));
  auto p = transformPoint(t, {1, 2, 3});
  EXPECT_DOUBLE_EQ(p[0], 3 + 3);
  EXPECT_DOUBLE_EQ(p[1], -2 + 2);
  EXPECT_DOUBLE_EQ(p[2], 5 - 1);
}

TEST(Model, SingularTransformIsNotInverted) {
  Transform t{};
  Transform inv;
  EXPECT_FALSE(invert(t, inv));
}

TEST(Model, SharedMeshCountsOnceStoredAndTwiceDrawn) {
  Model model;
  Mesh mesh;
  Primitive p;
  p.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  p.indices = {0, 1, 2};
  mesh.primitives.push_back(p);
  model.meshes.push_back(mesh);
  model.components.resize(2);
  model.components[0].mesh = 0;
  model.components[1].mesh = 0;
  model.components[1].transform = translation(2, 0, 0);
  EXPECT_EQ(model.triangleCount(), 1u);
  EXPECT_EQ(model.instancedTriangleCount(), 2u);
  EXPECT_EQ(checkModel(model), "");
}

TEST(Model, CheckFindsOutOfRangeIndexAndNaN) {
  Model model;
  Mesh mesh;
  Primitive p;
  p.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  p.indices = {0, 1, 3};
  mesh.primitives.push_back(p);
  model.meshes.push_back(mesh);
  EXPECT_NE(checkModel(model).find("out of range"), std::string::npos);
  model.meshes[0].primitives[0].indices = {0, 1, 2};
  model.meshes[0].primitives[0].positions[4] = std::nanf("");
  EXPECT_NE(checkModel(model).find("non-finite"), std::string::npos);
}
