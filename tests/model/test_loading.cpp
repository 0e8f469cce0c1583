// Loading: the HRP-2-class model as configured, and bad input that must give a clear error naming
// the file, line and element, never a crash.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/error.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/model/urdf.hpp"

namespace {

using namespace mcpc::model;
using ::testing::HasSubstr;

const std::string kHrp2Yaml = std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml";

TEST(Hrp2, HasThirtyJointsInStackOfTasksOrderAndPlausibleMass) {
  const Robot robot = load_robot(kHrp2Yaml);
  const std::vector<std::string> expected_prefixes = {"RLEG", "LLEG", "CHEST",
                                                      "HEAD", "RARM", "LARM"};
  const std::vector<int> counts = {6, 6, 2, 2, 7, 7};
  ASSERT_EQ(robot.model.joint_count(), 30);
  int j = 0;
  for (std::size_t group = 0; group < counts.size(); ++group) {
    for (int k = 0; k < counts[group]; ++k, ++j) {
      EXPECT_EQ(robot.model.bodies[j + 1].joint_name,
                expected_prefixes[group] + "_JOINT" + std::to_string(k));
    }
  }
  EXPECT_NEAR(robot.model.total_mass(), 58.0, 1.5);
  EXPECT_TRUE(robot.model.floating_base);
  // Half-sitting: both soles flat on z = 0 under the waist at 0.6487 m.
  Data data(robot.model);
  forward_kinematics(robot.model, data, robot.half_sitting_base, robot.half_sitting);
  for (const auto& foot : {"right_foot", "left_foot"}) {
    for (int frame : robot.contact(foot).points) {
      Eigen::Matrix3d R;
      Eigen::Vector3d p;
      frame_pose(robot.model, data, frame, R, p);
      EXPECT_NEAR(p.z(), 0.0, 1e-3) << robot.model.frames[frame].name;
      EXPECT_NEAR(R(2, 2), 1.0, 1e-6) << robot.model.frames[frame].name;
    }
  }
  // Limit overrides from the YAML win over the URDF.
  EXPECT_DOUBLE_EQ(robot.model.limits[robot.model.joint_index("HEAD_JOINT1")].position_max, 0.698);
}

class BadInput : public ::testing::Test {
 protected:
  std::string load_error(const std::string& xml) {
    try {
      (void)load_urdf_string(xml, "bad.urdf");
    } catch (const ModelError& error) {
      return error.what();
    }
    return "no error";
  }
  static std::string link(const std::string& name, double mass = 1.0) {
    return "<link name=\"" + name + "\"><inertial><mass value=\"" + std::to_string(mass) +
           "\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" "
           "izz=\"0.1\"/></inertial></link>\n";
  }
  static std::string joint(const std::string& name, const std::string& parent,
                           const std::string& child, const std::string& type = "revolute",
                           const std::string& axis = "0 0 1") {
    return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent +
           "\"/><child link=\"" + child + "\"/><axis xyz=\"" + axis +
           "\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/></joint>\n";
  }
};

TEST_F(BadInput, MalformedXmlNamesFileAndLine) {
  const std::string error = load_error("<robot name=\"r\">\n<link name=\"a\">\n</robot>");
  EXPECT_THAT(error, HasSubstr("bad.urdf:"));
  EXPECT_THAT(error, HasSubstr("malformed XML"));
}

TEST_F(BadInput, MissingInertiaOnAMovingLink) {
  const std::string xml = "<robot name=\"r\">\n" + link("a") + "<link name=\"b\"/>\n" +
                          joint("j", "a", "b") + "</robot>";
  EXPECT_THAT(load_error(xml), HasSubstr("moving link 'b' has no mass"));
}

TEST_F(BadInput, MovingLinkWithZeroMass) {
  const std::string xml =
      "<robot name=\"r\">\n" + link("a") +
      "<link name=\"b\"><inertial><mass value=\"0\"/><inertia ixx=\"0\" ixy=\"0\" "
      "ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial></link>\n" +
      joint("j", "a", "b") + "</robot>";
  EXPECT_THAT(load_error(xml), HasSubstr("moving link 'b' has no mass"));
}

TEST_F(BadInput, InvalidInertia) {
  const std::string negative =
      "<robot name=\"r\">\n<link name=\"a\"><inertial><mass value=\"-2\"/>"
      "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>"
      "</inertial></link>\n</robot>";
  EXPECT_THAT(load_error(negative),
              HasSubstr("link 'a' <inertial>: <mass value> must be a number >= 0"));
  const std::string triangle =
      "<robot name=\"r\">\n<link name=\"a\"><inertial><mass value=\"2\"/>"
      "<inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"5\"/>"
      "</inertial></link>\n</robot>";
  EXPECT_THAT(load_error(triangle), HasSubstr("triangle inequality"));
  const std::string missing =
      "<robot name=\"r\">\n<link name=\"a\"><inertial><mass value=\"2\"/>"
      "<inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\"/>"
      "</inertial></link>\n</robot>";
  EXPECT_THAT(load_error(missing), HasSubstr("bad.urdf:2: link 'a' <inertial>: <inertia izz>"));
  const std::string indefinite =
      "<robot name=\"r\">\n<link name=\"a\"><inertial><mass value=\"2\"/>"
      "<inertia ixx=\"0.1\" ixy=\"0.5\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/>"
      "</inertial></link>\n</robot>";
  EXPECT_THAT(load_error(indefinite), HasSubstr("not positive semi-definite"));
}

TEST_F(BadInput, ZeroLengthAxis) {
  const std::string xml = "<robot name=\"r\">\n" + link("a") + link("b") +
                          joint("hinge", "a", "b", "revolute", "0 0 0") + "</robot>";
  EXPECT_THAT(load_error(xml), HasSubstr("joint 'hinge' has a zero-length axis"));
}

TEST_F(BadInput, KinematicLoops) {
  const std::string two_parents = "<robot name=\"r\">\n" + link("a") + link("b") + link("c") +
                                  joint("j1", "a", "b") + joint("j2", "a", "c") +
                                  joint("j3", "b", "c") + "</robot>";
  EXPECT_THAT(load_error(two_parents),
              HasSubstr("kinematic loop: link 'c' is the child of joint 'j2'"));
  const std::string cycle = "<robot name=\"r\">\n" + link("a") + link("b") + link("c") +
                            joint("j1", "a", "b") + joint("j2", "c", "a") + joint("j3", "b", "c") +
                            "</robot>";
  EXPECT_THAT(load_error(cycle), HasSubstr("kinematic loop"));
}

TEST_F(BadInput, UnknownJointTypeAndMissingLink) {
  const std::string unknown = "<robot name=\"r\">\n" + link("a") + link("b") +
                              joint("spin", "a", "b", "spherical") + "</robot>";
  EXPECT_THAT(load_error(unknown), HasSubstr("joint 'spin': unknown joint type 'spherical'"));
  const std::string missing =
      "<robot name=\"r\">\n" + link("a") + joint("j", "a", "ghost") + "</robot>";
  EXPECT_THAT(load_error(missing), HasSubstr("child link 'ghost' does not exist"));
}

TEST_F(BadInput, MeshGeometryGivesAWarningNotAnError) {
  const std::string xml =
      "<robot name=\"r\">\n<link name=\"a\"><inertial><mass value=\"1\"/><inertia "
      "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>"
      "<collision><geometry><mesh filename=\"a.stl\"/></geometry></collision></link>\n</robot>";
  const Model model = load_urdf_string(xml, "mesh.urdf");
  ASSERT_EQ(last_load_warnings().size(), 1u);
  EXPECT_THAT(last_load_warnings()[0], HasSubstr("mesh collision geometry is not loaded"));
  EXPECT_TRUE(model.shapes.empty());
}

std::filesystem::path write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path;
}

TEST(BadRobotYaml, UnknownLinkInAContactDefinition) {
  const auto dir = std::filesystem::temp_directory_path() / "mcpc_bad_yaml";
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.urdf",
                             dir / "hrp2.urdf", std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir / "bad.yaml")
      << "urdf: hrp2.urdf\nbase: floating\ncontacts:\n"
         "  - name: right_foot\n    link: RLEG_LINK9\n    points: [RLEG_SOLE]\n";
  try {
    (void)load_robot((dir / "bad.yaml").string());
    FAIL() << "no error";
  } catch (const ModelError& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("bad.yaml:5: contacts[0].link: unknown link 'RLEG_LINK9' (contact "
                          "'right_foot')"));
  }
  std::ofstream(dir / "bad2.yaml") << "urdf: hrp2.urdf\nhalf_sitting:\n  KNEE: 0.3\n";
  EXPECT_THROW((void)load_robot((dir / "bad2.yaml").string()), ModelError);
}

// Runs `mcpc model id` with the given standard input; returns exit code and captured output.
std::pair<int, std::string> run_model_id(const std::string& args, const std::string& input) {
  const auto in = write_temp("mcpc_id_input.txt", input);
  const std::string command =
      std::string(MCPC_BINARY_DIR) + "/bin/mcpc model id " + args + " < " + in.string() + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  std::string output;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = ::pclose(pipe);
  return {WEXITSTATUS(status), output};
}

TEST(ModelIdCommand, FixedBaseRoundTripAndWrongColumnCount) {
  const std::string urdf = std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.urdf";
  std::string zeros;
  for (int i = 0; i < 90; ++i) zeros += i ? ",0" : "0";
  auto [code, output] = run_model_id(urdf + " --fixed-base", zeros + "\n");
  EXPECT_EQ(code, 0) << output;
  std::istringstream values(output);
  int count = 0;
  double value;
  while (values >> value) ++count;
  EXPECT_EQ(count, 30);
  std::tie(code, output) = run_model_id(urdf + " --fixed-base", zeros + "\n1 2 3\n");
  EXPECT_EQ(code, 1);
  EXPECT_THAT(output, HasSubstr("stdin line 2: expected 90 numbers"));
  std::tie(code, output) = run_model_id(urdf, "1 2 x\n");
  EXPECT_EQ(code, 1);
  EXPECT_THAT(output, HasSubstr("'x' is not a finite number"));
}

}  // namespace
