// The optimize pipeline's bookkeeping: the report has input/output summaries and a stage list.
#include <gtest/gtest.h>

#include "pipeline/pipeline.h"

using namespace mepack;

namespace {
Model twoTriangleModel() {
  Model model;
  Primitive p;
  p.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  p.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  p.indices = {0, 1, 2};
  model.meshes.push_back({"tri", {p}});
  model.components.resize(2);
  model.components[0].mesh = 0;
  model.components[1].mesh = 0;
  model.components[1].properties.push_back({"Pset", "A", "xy", "m", PropertyType::String});
  return model;
}
}  // namespace

TEST(Pipeline, ReportCountsTheModelBeforeAndAfter) {
  Model model = twoTriangleModel();
  PipelineReport report = runPipeline(model, {});
  const auto& in = report.json["input"];
  EXPECT_EQ(in["components"], 2);
  EXPECT_EQ(in["meshes"], 1);
  EXPECT_EQ(in["triangles"], 1);
  EXPECT_EQ(in["drawn_triangles"], 2);
  EXPECT_EQ(in["vertices"], 3);
  EXPECT_EQ(in["bytes"]["positions"], 36);
  EXPECT_EQ(in["bytes"]["normals"], 36);
  EXPECT_EQ(in["bytes"]["indices"], 12);
  EXPECT_EQ(in["bytes"]["properties"], 8);
  EXPECT_EQ(report.json["output"], in);
  EXPECT_TRUE(report.json["stages"].is_array());
  EXPECT_TRUE(report.json["seconds"].is_number());
}
