// The decoder against the shared example catalogue (schemas/examples): every valid example
// decodes; every invalid one yields its declared {pointer, code}; nothing crashes on garbage.
// tests/schema/validate_examples.mjs checks the same files with ajv against the JSON Schema.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "engine/model/builders.h"
#include "jobs/job.h"

namespace dlcc::jobs {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& path) {
  std::ifstream file(path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::vector<fs::path> Files(const std::string& folder) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(fs::path(DLCC_EXAMPLES_DIR) / folder)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string Describe(const std::vector<Problem>& problems) {
  std::string text;
  for (const Problem& p : problems) text += "  " + p.pointer + " " + p.code + ": " + p.message + "\n";
  return text;
}

TEST(JobDecoder, EveryValidExampleDecodes) {
  const auto files = Files("valid");
  ASSERT_GE(files.size(), 8u);
  for (const fs::path& file : files) {
    DecodeResult result = DecodeJobText(Read(file));
    EXPECT_TRUE(result.job.has_value()) << file.filename() << "\n" << Describe(result.problems);
  }
}

TEST(JobDecoder, EveryInvalidExampleGivesItsDeclaredProblems) {
  const auto files = Files("invalid");
  ASSERT_GE(files.size(), 30u);
  for (const fs::path& file : files) {
    const nlohmann::json example = nlohmann::json::parse(Read(file));
    DecodeResult result = DecodeJob(example.at("job"));
    EXPECT_FALSE(result.job.has_value()) << file.filename();
    for (const auto& expected : example.at("expect")) {
      const std::string pointer = expected.at("pointer");
      const std::string code = expected.at("code");
      bool found = false;
      for (const Problem& p : result.problems) found = found || (p.pointer == pointer && p.code == code);
      EXPECT_TRUE(found) << file.filename() << ": expected " << pointer << " " << code << ", got\n"
                         << Describe(result.problems);
    }
    for (const Problem& p : result.problems) {
      EXPECT_FALSE(p.message.empty()) << file.filename();
      EXPECT_TRUE(p.pointer.empty() || p.pointer[0] == '/') << p.pointer;
    }
  }
}

TEST(JobDecoder, ReportsEveryProblemNotJustTheFirst) {
  const std::string text = R"({"schema": "dlcc.job/1", "robot": {"preset": "arm2"},
    "task": {"path": {"type": "linear", "start_m": [0.1, 0.1], "end_m": [0.2]},
             "time_law": "septic", "duration_s": -1}, "colour": "red"})";
  DecodeResult result = DecodeJobText(text);
  ASSERT_FALSE(result.job);
  std::set<std::string> pointers;
  for (const Problem& p : result.problems) pointers.insert(p.pointer);
  EXPECT_TRUE(pointers.count("/task/path/end_m"));
  EXPECT_TRUE(pointers.count("/task/time_law"));
  EXPECT_TRUE(pointers.count("/task/duration_s"));
  EXPECT_TRUE(pointers.count("/colour"));
}

TEST(JobDecoder, GarbageNeverCrashes) {
  const char* inputs[] = {"", "null", "[]", "42", "\"job\"", "{", "{\"schema\": null}",
                          "{\"robot\": [], \"task\": 1}", "{\"robot\": {\"planar_chain\": {\"links\": [1, null, {}]}}}",
                          "{\"robot\": {\"urdf\": {\"xml\": \"<robot>\", \"active_joints\": [1]}}}",
                          "{\"task\": {\"path\": {\"type\": \"waypoints\", \"points_m\": [[1e308, 1e308], [\"a\"]]}}}",
                          "{\"given_path\": {\"samples\": 1e20}}", "{\"constraints\": {\"jerk_max_rad_s3\": []}}"};
  for (const char* input : inputs) {
    DecodeResult result = DecodeJobText(input);
    EXPECT_FALSE(result.job.has_value()) << input;
    EXPECT_FALSE(result.problems.empty()) << input;
  }
  EXPECT_EQ(DecodeJobText("{").problems.front().code, "not_json");
}

// Regression (issue 5): a number beyond double's range is nlohmann's out_of_range, not a
// parse_error; it escaped DecodeJobText and became a 500 in dlccd.
TEST(JobDecoder, NumberOverflowIsNotJsonNotAnException) {
  const DecodeResult result = DecodeJobText("{\"task\": {\"duration_s\": 1e400}}");
  ASSERT_EQ(result.problems.size(), 1u);
  EXPECT_EQ(result.problems.front().code, "not_json");
  EXPECT_EQ(result.problems.front().pointer, "");
}

// A count over the limit that applies gets one `over_limit` problem naming that limit: the
// engine's by default (dlcc solve), the server's when dlccd passes its own, so one retry fixes it.
TEST(JobDecoder, CountsOverTheLimitNameTheLimitThatApplies) {
  nlohmann::json job = nlohmann::json::parse(Read(fs::path(DLCC_EXAMPLES_DIR) / "valid/arm2-line.json"));
  auto only_problem = [](const DecodeResult& result) {
    EXPECT_FALSE(result.job);
    EXPECT_EQ(result.problems.size(), 1u) << Describe(result.problems);
    return result.problems.empty() ? Problem{} : result.problems.front();
  };
  job["discretization"] = {{"set_points", 6000}};
  Problem p = only_problem(DecodeJob(job));
  EXPECT_EQ(p.pointer, "/discretization/set_points");
  EXPECT_EQ(p.code, "over_limit");
  EXPECT_EQ(p.message, "at most 5000 set points are allowed here (max_set_points), got 6000");
  const JobLimits server{.max_set_points = 2000, .max_starts = 2};
  p = only_problem(DecodeJob(job, server));
  EXPECT_EQ(p.message, "at most 2000 set points are allowed here (max_set_points), got 6000");
  job["discretization"] = {{"set_points", 2000}};
  EXPECT_TRUE(DecodeJob(job, server).job);
  job["discretization"] = {{"set_points", 1}};
  EXPECT_EQ(only_problem(DecodeJob(job, server)).code, "out_of_range");

  job["discretization"] = {{"set_points", 40}};
  job["refine"] = {{"mesh_study", {20, 40, 3000}}};
  p = only_problem(DecodeJob(job, server));
  EXPECT_EQ(p.pointer, "/refine/mesh_study/2");
  EXPECT_EQ(p.code, "over_limit");
  job.erase("refine");
  job["solver"] = {{"starts", {{{"type", "given_path"}}, {{"type", "joint_line"}}, {{"type", "perturbed"}}}}};
  EXPECT_TRUE(DecodeJob(job).job);
  p = only_problem(DecodeJob(job, server));
  EXPECT_EQ(p.pointer, "/solver/starts");
  EXPECT_EQ(p.message, "at most 2 starts are allowed here (max_starts), got 3");
}

// The payload: a point mass by default; shapes give their textbook inertias per kg in the tool
// link's axes (box (b^2 + c^2) / 12 ..., cylinder r^2 / 2 along its axis and (3 r^2 + l^2) / 12
// across, sphere 2 r^2 / 5); the numbers as given; the offset as given.
TEST(JobDecoder, APayloadIsAPointUnlessGivenAndShapesGiveTheirTextbookInertias) {
  nlohmann::json job = nlohmann::json::parse(Read(fs::path(DLCC_EXAMPLES_DIR) / "valid/arm2-line.json"));
  DecodeResult plain = DecodeJob(job);
  ASSERT_TRUE(plain.job) << Describe(plain.problems);
  EXPECT_TRUE(plain.job->model.tool.payload.IsPointAtTool());
  auto payload_of = [&](const nlohmann::json& payload) {
    nlohmann::json with = job;
    with["payload"] = payload;
    DecodeResult result = DecodeJob(with);
    EXPECT_TRUE(result.job) << payload.dump() << "\n" << Describe(result.problems);
    return result.job ? result.job->model.tool.payload : engine::PayloadBody{};
  };
  const engine::PayloadBody box = payload_of(
      {{"com_offset_m", {0.05, -0.01, 0.02}}, {"shape", {{"type", "box"}, {"size_m", {0.1, 0.06, 0.04}}}}});
  EXPECT_EQ(box.com_offset_m, Eigen::Vector3d(0.05, -0.01, 0.02));
  EXPECT_DOUBLE_EQ(box.inertia_per_kg_m2(0, 0), (0.06 * 0.06 + 0.04 * 0.04) / 12.0);
  EXPECT_DOUBLE_EQ(box.inertia_per_kg_m2(1, 1), (0.1 * 0.1 + 0.04 * 0.04) / 12.0);
  EXPECT_DOUBLE_EQ(box.inertia_per_kg_m2(2, 2), (0.1 * 0.1 + 0.06 * 0.06) / 12.0);
  EXPECT_EQ(box.inertia_per_kg_m2(0, 1), 0.0);
  const engine::PayloadBody cylinder = payload_of(
      {{"shape", {{"type", "cylinder"}, {"radius_m", 0.03}, {"length_m", 0.2}, {"axis", "y"}}}});
  EXPECT_DOUBLE_EQ(cylinder.inertia_per_kg_m2(1, 1), 0.5 * 0.03 * 0.03);
  EXPECT_DOUBLE_EQ(cylinder.inertia_per_kg_m2(0, 0), (3 * 0.03 * 0.03 + 0.2 * 0.2) / 12.0);
  EXPECT_DOUBLE_EQ(cylinder.inertia_per_kg_m2(2, 2), (3 * 0.03 * 0.03 + 0.2 * 0.2) / 12.0);
  EXPECT_TRUE(cylinder.com_offset_m.isZero(0.0));
  const engine::PayloadBody sphere = payload_of({{"shape", {{"type", "sphere"}, {"radius_m", 0.05}}}});
  EXPECT_EQ(sphere.inertia_per_kg_m2, Eigen::Matrix3d::Identity() * (0.4 * 0.05 * 0.05));
  const engine::PayloadBody numbers = payload_of(
      {{"inertia_per_kg_m2", {{"ixx", 0.002}, {"iyy", 0.003}, {"izz", 0.004}, {"ixy", 0.0005}, {"iyz", -0.0002}}}});
  EXPECT_EQ(numbers.inertia_per_kg_m2(0, 1), 0.0005);
  EXPECT_EQ(numbers.inertia_per_kg_m2(1, 0), 0.0005);
  EXPECT_EQ(numbers.inertia_per_kg_m2(2, 1), -0.0002);
  EXPECT_EQ(numbers.inertia_per_kg_m2(0, 2), 0.0);
  // Everything at its default is the point mass again.
  EXPECT_TRUE(payload_of({{"com_offset_m", {0, 0, 0}}}).IsPointAtTool());
}

// A URDF joint without a motor entry takes <limit effort velocity>; a gear scales the motor's
// values to the joint (G k1, w0 / G) and reflects the rotor inertia (G^2 J); the result says which.
TEST(JobDecoder, MotorsDefaultToTheUrdfLimitsAndGearsScaleToTheJoint) {
  nlohmann::json job =
      nlohmann::json::parse(Read(fs::path(DLCC_EXAMPLES_DIR) / "invalid/48-urdf-missing-motor.json"))["job"];
  std::string& xml = job["robot"]["urdf"]["xml"].get_ref<std::string&>();
  const std::string none = "effort=\"0\" velocity=\"0\"";
  ASSERT_NE(xml.find(none), std::string::npos);
  xml.replace(xml.find(none), none.size(), "effort=\"12.5\" velocity=\"3.5\"");
  job["robot"]["urdf"]["motors"]["shoulder"] = {
      {"stall_torque_Nm", 0.5}, {"no_load_speed_rad_s", 300.0}, {"gear_ratio", 50.0},
      {"rotor_inertia_kgm2", 2e-5}};
  DecodeResult result = DecodeJob(job);
  ASSERT_TRUE(result.job) << Describe(result.problems);
  const engine::Model& model = result.job->model;
  EXPECT_EQ(model.motors[0].stall_torque_Nm, 25.0);
  EXPECT_EQ(model.motors[0].no_load_speed_rad_s, 6.0);
  EXPECT_DOUBLE_EQ(model.bodies[model.dof_body[0]].armature_kgm2, 2500 * 2e-5);
  EXPECT_EQ(model.motors[1].stall_torque_Nm, 12.5);
  EXPECT_EQ(model.motors[1].no_load_speed_rad_s, 3.5);
  EXPECT_EQ(model.bodies[model.dof_body[1]].armature_kgm2, 0.0);
  EXPECT_EQ(result.job->motor_sources, (std::vector<std::string>{"job", "urdf_limit"}));
}

// robot.motions: a moving joint becomes a driven joint of the model, a motion that never moves is
// a posture (no driven joint), a preset's posture gives way to a motion, and the combinations dlcc
// does not compute are refused where they are stated.
TEST(JobDecoder, MotionsDriveHeldJointsAndRefuseWhatIsNotComputed) {
  const nlohmann::json base = nlohmann::json::parse(Read(fs::path(DLCC_EXAMPLES_DIR) / "valid/biped10-line.json"));
  nlohmann::json walking = base;
  walking["robot"]["motions"] = {
      {"l_knee", {{"fourier", {{"period_s", 2.0}, {"mean_rad", 0.0}, {"sin_rad", {0.02}}}}}},
      {"l_shoulder", {{"samples", {{"t_s", {0.0, 0.5, 1.0}}, {"q_rad", {-1.5, -1.4, -1.5}}}}}},
      {"r_hip", {{"constant_rad", 0.1}}}};
  DecodeResult result = DecodeJob(walking);
  ASSERT_TRUE(result.job) << Describe(result.problems);
  const engine::Model& model = result.job->model;
  ASSERT_EQ(model.driven.size(), 2u);
  std::set<std::string> driven;
  for (const engine::DrivenJoint& d : model.driven) driven.insert(d.name);
  EXPECT_EQ(driven, (std::set<std::string>{"l_knee", "l_shoulder"}));
  EXPECT_EQ(model.dof(), 2);

  auto problems_of = [](const nlohmann::json& job) {
    DecodeResult r = DecodeJob(job);
    EXPECT_FALSE(r.job);
    std::set<std::string> found;
    for (const Problem& p : r.problems) found.insert(p.pointer + " " + p.code);
    return found;
  };
  // Jerk limits under the linear hold need the legs' rate in time: refused.
  nlohmann::json linear = walking;
  linear["verification"] = {{"hold", "linear"}};
  EXPECT_TRUE(problems_of(linear).count("/constraints/jerk_max_rad_s3 unsupported"));
  nlohmann::json refine_linear = walking;
  refine_linear["refine"] = {{"hold", "linear"}};
  EXPECT_TRUE(problems_of(refine_linear).count("/constraints/jerk_max_rad_s3 unsupported"));
  // Without jerk limits the linear hold is fine.
  linear["constraints"].erase("jerk_max_rad_s3");
  EXPECT_TRUE(DecodeJob(linear).job) << Describe(DecodeJob(linear).problems);
  // No held joint to drive on a planar chain or on arm2.
  nlohmann::json chain = nlohmann::json::parse(Read(fs::path(DLCC_EXAMPLES_DIR) / "valid/planar-chain-arm.json"));
  chain["robot"]["motions"] = {{"j1", {{"constant_rad", 0.0}}}};
  EXPECT_TRUE(problems_of(chain).count("/robot/motions unsupported"));
  nlohmann::json arm2 = nlohmann::json::parse(Read(fs::path(DLCC_EXAMPLES_DIR) / "valid/arm2-line.json"));
  arm2["robot"]["motions"] = {{"shoulder", {{"constant_rad", 0.0}}}};
  EXPECT_TRUE(problems_of(arm2).count("/robot/motions/shoulder unknown_joint"));
  // A support schedule needs a second foot: biped10 has one, a planar chain on a foot does not.
  nlohmann::json chain_phases = nlohmann::json::parse(Read(fs::path(DLCC_EXAMPLES_DIR) / "valid/planar-chain-arm.json"));
  chain_phases["robot"]["support_phases"] = {{{"until_s", 5.0}, {"stance", "left"}}};
  EXPECT_TRUE(problems_of(chain_phases).count("/robot/support_phases unsupported"));
  nlohmann::json biped_phases = base;
  biped_phases["robot"]["support_phases"] = {{{"until_s", 0.4}, {"stance", "left"}}, {{"until_s", 1.0}, {"stance", "double"}}};
  DecodeResult placed = DecodeJob(biped_phases);
  ASSERT_TRUE(placed.job) << Describe(placed.problems);
  ASSERT_EQ(placed.job->model.support->phases.size(), 2u);
  EXPECT_EQ(placed.job->model.support->phases[1].stance, engine::Stance::kDouble);
  // A fixed joint cannot be driven; a motion that is not an object is a type problem.
  nlohmann::json fixed = base;
  fixed["robot"]["motions"] = {{"r_tool", {{"constant_rad", 0.0}}}, {"l_hip", 3}};
  const std::set<std::string> found = problems_of(fixed);
  EXPECT_TRUE(found.count("/robot/motions/l_hip type")) << found.size();
}

// A URDF biped names its other foot in support.other_foot_link: then a support schedule stands on
// it as on the preset's, and a link the URDF does not have is pointed at.
TEST(JobDecoder, AUrdfBipedNamesItsOtherFootForASupportSchedule) {
  nlohmann::json job = nlohmann::json::parse(Read(fs::path(DLCC_EXAMPLES_DIR) / "valid/biped10-line-split-stance.json"));
  const nlohmann::json preset_robot = job["robot"];
  job["robot"] = {{"urdf",
                   {{"xml", std::string(engine::PresetUrdf("biped10"))},
                    {"active_joints", {"r_shoulder", "r_elbow"}},
                    {"posture_rad", {{"l_shoulder", -1.5707963267948966}}},
                    {"tool", {{"link", "r_hand"}, {"offset_m", {0.0, 0.0, 0.0}}}},
                    {"tip_mass_kg", 0.11},
                    {"support", {{"ankle_m", {0.0, 0.0}}, {"heel_m", 0.05}, {"toe_m", 0.072}, {"other_foot_link", "r_foot"}}}}},
                  {"motions", preset_robot["motions"]},
                  {"support_phases", {{{"until_s", 0.2}, {"stance", "left"}}, {{"until_s", 0.6}, {"stance", "right"}},
                                      {{"until_s", 1.0}, {"stance", "double"}}}}};
  DecodeResult result = DecodeJob(job);
  ASSERT_TRUE(result.job) << Describe(result.problems);
  const engine::Support& support = *result.job->model.support;
  ASSERT_EQ(support.phases.size(), 3u);
  EXPECT_NEAR(support.phases[1].lower_x_m, std::sin(0.1) - 0.05, 1e-12);  // the right foot's heel
  EXPECT_NEAR(support.phases[2].upper_x_m, std::sin(0.1) + 0.072, 1e-12);  // the front toe
  // The same phases on the preset place the same extents.
  nlohmann::json preset = job;
  preset["robot"] = preset_robot;
  preset["robot"]["support_phases"] = job["robot"]["support_phases"];
  DecodeResult same = DecodeJob(preset);
  ASSERT_TRUE(same.job) << Describe(same.problems);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(same.job->model.support->phases[k].lower_x_m, support.phases[k].lower_x_m) << k;
    EXPECT_EQ(same.job->model.support->phases[k].upper_x_m, support.phases[k].upper_x_m) << k;
  }
  // A misspelt link, and a URDF support without the key: each pointed at.
  nlohmann::json misspelt = job;
  misspelt["robot"]["urdf"]["support"]["other_foot_link"] = "r_fot";
  DecodeResult bad = DecodeJob(misspelt);
  ASSERT_FALSE(bad.job);
  ASSERT_FALSE(bad.problems.empty());
  EXPECT_EQ(bad.problems.front().pointer, "/robot/urdf/support/other_foot_link") << Describe(bad.problems);
  EXPECT_EQ(bad.problems.front().code, "unknown_joint");
  nlohmann::json one_foot = job;
  one_foot["robot"]["urdf"]["support"].erase("other_foot_link");
  DecodeResult none = DecodeJob(one_foot);
  ASSERT_FALSE(none.job);
  EXPECT_EQ(none.problems.front().pointer, "/robot/support_phases") << Describe(none.problems);
  EXPECT_EQ(none.problems.front().code, "unsupported");
}

TEST(JobDecoder, PointerEscapesTildeAndSlash) {
  EXPECT_EQ(JoinPointer("/motors", "a/b~c"), "/motors/a~1b~0c");
}

}  // namespace
}  // namespace dlcc::jobs
