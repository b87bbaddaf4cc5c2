// The support schedule (support_schedule.h): phases placed from the feet where the model has
// them, the ZMP terms carrying their time's extent, and the schedules that cannot stand refused.
#include <cmath>
#include <map>
#include <string>
#include <variant>

#include <gtest/gtest.h>

#include "engine/dynamics/dynamics.h"
#include "engine/dynamics/support_schedule.h"
#include "engine/model/builders.h"

namespace dlcc::engine {
namespace {

// biped10 in a split stance: the left leg (0.5 m) leans forward by 0.1 rad from the left ankle,
// the right leg reaches forward by as much from the hip, the pelvis and both feet level: the right
// ankle lands at x = 0.5 sin(0.1) + 0.5 sin(0.1) = sin(0.1) m, on the ground.
std::map<std::string, JointMotion> SplitStance() {
  return {{"l_ankle", JointMotion::Constant(-0.1)}, {"l_hip", JointMotion::Constant(0.1)},
          {"r_hip", JointMotion::Constant(0.1)}, {"r_ankle", JointMotion::Constant(-0.1)}};
}

Model Biped(const std::map<std::string, JointMotion>& motions) {
  ModelOrErrors built = BuildPresetWithMotions("biped10", motions);
  EXPECT_TRUE(std::holds_alternative<Model>(built));
  return std::get<Model>(std::move(built));
}

TEST(SupportSchedule, DoubleSupportRunsFromTheRearHeelToTheFrontToe) {
  Model model = Biped(SplitStance());
  const double heel = model.support->heel_m, toe = model.support->toe_m;
  ASSERT_FALSE(PlaceSupportPhases(&model, {{0.5, Stance::kLeft}, {1.0, Stance::kDouble}}));
  ASSERT_EQ(model.support->phases.size(), 2u);
  std::string why;
  EXPECT_TRUE(model.IsValid(&why)) << why;
  EXPECT_EQ(model.support->phases[0].lower_x_m, -heel);
  EXPECT_EQ(model.support->phases[0].upper_x_m, toe);
  EXPECT_NEAR(model.support->phases[1].lower_x_m, -heel, 1e-15);
  EXPECT_NEAR(model.support->phases[1].upper_x_m, std::sin(0.1) + toe, 1e-12);
  // The ZMP terms carry the extent of their time's phase (a boundary belongs to the earlier one,
  // times past the last phase to the last).
  DynamicsData data(model);
  const Eigen::VectorXd q = Eigen::Vector2d(-0.3, 2.6), zero = Eigen::VectorXd::Zero(2);
  for (const auto& [t, upper] : std::map<double, double>{{0.0, toe}, {0.5, toe}, {0.5000001, std::sin(0.1) + toe},
                                                         {1.0, std::sin(0.1) + toe}, {3.0, std::sin(0.1) + toe}}) {
    data.SetTime(model, t);
    EXPECT_NEAR(ComputeZmp(model, data, q, zero, zero).upper_x_m, upper, 1e-12) << "t = " << t;
  }
  // Without a schedule the stance foot holds throughout.
  const Model standing = *BuildPreset("biped10");
  DynamicsData still(standing);
  still.SetTime(standing, 0.9);
  EXPECT_EQ(ComputeZmp(standing, still, q, zero, zero).upper_x_m, toe);
}

TEST(SupportSchedule, SchedulesThatCannotStandAreRefusedWithTheirPhase) {
  // The right foot swings during double support: it is off the ground.
  Model swinging = Biped({{"r_hip", JointMotion::Fourier(1.0, 0.0, {}, {0.2})}});
  auto error = PlaceSupportPhases(&swinging, {{0.2, Stance::kLeft}, {1.0, Stance::kDouble}});
  ASSERT_TRUE(error);
  EXPECT_EQ(error->phase, 1);
  EXPECT_NE(error->message.find("above the ground"), std::string::npos) << error->message;
  EXPECT_TRUE(swinging.support->phases.empty());
  // The right foot cannot take the robot's weight in the air (0.5 (1 - cos 0.2) = 0.00997 m up).
  Model lifted = Biped({{"r_hip", JointMotion::Constant(0.2)}});
  error = PlaceSupportPhases(&lifted, {{0.4, Stance::kLeft}, {1.0, Stance::kRight}});
  ASSERT_TRUE(error);
  EXPECT_EQ(error->phase, 1);
  EXPECT_NE(error->message.find("right foot is to carry the robot"), std::string::npos) << error->message;
  EXPECT_NE(error->message.find("0.00997 m above"), std::string::npos) << error->message;
  // Nor can the left foot after a right stance in which the left knee bent (the left foot, the
  // root, lifts with the shank).
  Model bending = Biped({{"l_knee", JointMotion::Samples({0.0, 0.5, 1.0}, {0.0, 0.4, 0.4})}});
  error = PlaceSupportPhases(&bending, {{0.5, Stance::kRight}, {1.0, Stance::kLeft}});
  ASSERT_TRUE(error);
  EXPECT_EQ(error->phase, 1);
  EXPECT_NE(error->message.find("left foot is to carry the robot"), std::string::npos) << error->message;
  // Phases must end in order.
  Model standing = Biped({});
  error = PlaceSupportPhases(&standing, {{0.6, Stance::kLeft}, {0.6, Stance::kDouble}});
  ASSERT_TRUE(error);
  EXPECT_EQ(error->phase, 1);
}

// Each phase is placed from the one before: left, right and left again in the split stance
// (the gait never moves, so the root comes down where it stood), each stance foot's own extent.
TEST(SupportSchedule, APhasePlacesTheRobotWhereThePreviousOneLeftIt) {
  Model model = Biped(SplitStance());
  const double heel = model.support->heel_m, toe = model.support->toe_m;
  ASSERT_FALSE(PlaceSupportPhases(&model, {{0.2, Stance::kLeft}, {0.6, Stance::kRight}, {1.0, Stance::kLeft}}));
  std::string why;
  EXPECT_TRUE(model.IsValid(&why)) << why;
  const auto& phases = model.support->phases;
  ASSERT_EQ(phases.size(), 3u);
  EXPECT_NEAR(phases[1].anchor_p.x(), std::sin(0.1), 1e-12);
  EXPECT_NEAR(phases[1].anchor_p.z(), 0.0, 1e-12);
  EXPECT_NEAR(phases[1].lower_x_m, std::sin(0.1) - heel, 1e-12);
  EXPECT_NEAR(phases[1].upper_x_m, std::sin(0.1) + toe, 1e-12);
  EXPECT_LT((phases[2].anchor_R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_LT(phases[2].anchor_p.norm(), 1e-12);
  EXPECT_NEAR(phases[2].upper_x_m, toe, 1e-12);
  // With the gait standing still, standing on either foot is the same robot in the world: the
  // ZMP terms agree (the base at the identity throughout, computed through the right foot).
  DynamicsData data(model);
  const Eigen::VectorXd q = Eigen::Vector2d(-0.3, 2.6), qd = Eigen::Vector2d(0.4, -1.1), qdd = Eigen::Vector2d(2.0, 3.0);
  data.SetTime(model, 0.1);
  const ZmpTerms left = ComputeZmp(model, data, q, qd, qdd);
  data.SetTime(model, 0.4);
  const ZmpTerms right = ComputeZmp(model, data, q, qd, qdd);
  EXPECT_NEAR(left.numerator_0, right.numerator_0, 1e-12);
  EXPECT_NEAR(left.denominator_0, right.denominator_0, 1e-12);
  EXPECT_NEAR(right.upper_x_m, std::sin(0.1) + toe, 1e-12);
}

}  // namespace
}  // namespace dlcc::engine
