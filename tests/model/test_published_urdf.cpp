// URDFs as published: principal moments that miss the triangle inequality by a few percent (as
// CAD exports do) load with one warning naming the links and the size of the violation, or are
// refused or balanced on request; mesh collision geometry gives one summary line. Bad masses and
// inertias that are not positive semi-definite stay errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <filesystem>
#include <fstream>
#include <string>

#include "mcpc/model/error.hpp"
#include "mcpc/model/robot.hpp"
#include "mcpc/model/urdf.hpp"

namespace mcpc::model {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// A link with a diagonal inertia and, optionally, a mesh collision.
std::string link(const std::string& name, double ixx, double iyy, double izz, bool mesh = false,
                 const std::string& mass = "1") {
  std::string text = "<link name=\"" + name + "\"><inertial><mass value=\"" + mass +
                     "\"/><inertia ixx=\"" + std::to_string(ixx) + "\" ixy=\"0\" ixz=\"0\" iyy=\"" +
                     std::to_string(iyy) + "\" iyz=\"0\" izz=\"" + std::to_string(izz) +
                     "\"/></inertial>";
  if (mesh)
    text += "<collision><geometry><mesh filename=\"" + name + ".stl\"/></geometry></collision>";
  return text + "</link>\n";
}

std::string joint(const std::string& name, const std::string& parent, const std::string& child) {
  return "<joint name=\"" + name + "\" type=\"revolute\"><parent link=\"" + parent +
         "\"/><child link=\"" + child +
         "\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" "
         "velocity=\"1\"/></joint>\n";
}

// A base and two small links whose moments miss I1 + I2 >= I3: by 5 % (hand) and 2 % (finger).
std::string cad_export() {
  return "<robot name=\"cad\">\n" + link("base", 0.1, 0.1, 0.1) +
         link("hand", 0.01, 0.01, 0.021053) + link("finger", 0.001, 0.001, 0.0020408) +
         joint("j1", "base", "hand") + joint("j2", "hand", "finger") + "</robot>";
}

std::string load_error(const std::string& xml, const LoadOptions& options = {}) {
  try {
    (void)load_urdf_string(xml, "test.urdf", options);
  } catch (const ModelError& error) {
    return error.what();
  }
  return "";
}

TEST(PublishedUrdf, TriangleViolationsLoadWithOneWarningNamingLinksAndSize) {
  const Model model = load_urdf_string(cad_export(), "cad.urdf");
  EXPECT_EQ(model.joint_count(), 2);
  ASSERT_EQ(last_load_warnings().size(), 1u);
  const std::string& warning = last_load_warnings()[0];
  EXPECT_THAT(warning, HasSubstr("cad.urdf: 2 links' principal moments miss the triangle"));
  EXPECT_THAT(warning, HasSubstr("hand 5 %"));
  EXPECT_THAT(warning, HasSubstr("finger 2 %"));
  EXPECT_LT(warning.find("hand"), warning.find("finger")) << "largest violation first";
  // Loaded as given: the hand keeps its I3.
  EXPECT_NEAR(model.bodies[1].inertia.inertia_com(2, 2), 0.021053, 1e-12);
}

TEST(PublishedUrdf, InertiaCheckErrorRefusesNamingTheLink) {
  LoadOptions options;
  options.inertia = InertiaCheck::error;
  const std::string error = load_error(cad_export(), options);
  EXPECT_THAT(error, HasSubstr("link 'hand' <inertial>: principal moments violate the triangle "
                               "inequality (I1 + I2 >= I3) by 5 % of I3"));
}

TEST(PublishedUrdf, InertiaCheckBalanceRaisesTheLargestMomentToTheSumOfTheOthers) {
  LoadOptions options;
  options.inertia = InertiaCheck::balance;
  const Model model = load_urdf_string(cad_export(), "cad.urdf", options);
  ASSERT_EQ(last_load_warnings().size(), 1u);
  EXPECT_THAT(last_load_warnings()[0], HasSubstr("balanced"));
  for (int body = 1; body <= 2; ++body) {
    const Eigen::Vector3d moments =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(model.bodies[body].inertia.inertia_com)
            .eigenvalues();
    EXPECT_NEAR(moments(0) + moments(1), moments(2), 1e-12 * moments(2)) << body;
  }
  EXPECT_NEAR(model.bodies[1].inertia.inertia_com(2, 2), 0.02, 1e-12);
}

TEST(PublishedUrdf, RobotYamlKeyChoosesTheCheckAndTheLoadOptionOverridesIt) {
  const auto dir = std::filesystem::temp_directory_path() / "mcpc_published_urdf";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "cad.urdf") << cad_export();
  std::ofstream(dir / "strict.yaml") << "urdf: cad.urdf\nbase: fixed\ninertia_check: error\n";
  EXPECT_THROW((void)load_robot((dir / "strict.yaml").string()), ModelError);
  RobotLoadOptions lenient;
  lenient.inertia = InertiaCheck::warn;
  EXPECT_NO_THROW((void)load_robot((dir / "strict.yaml").string(), lenient));
  std::ofstream(dir / "typo.yaml") << "urdf: cad.urdf\ninertia_check: sometimes\n";
  try {
    (void)load_robot((dir / "typo.yaml").string());
    FAIL() << "an unknown inertia_check must be refused";
  } catch (const ModelError& error) {
    EXPECT_THAT(error.what(), HasSubstr("typo.yaml:2: inertia_check"));
    EXPECT_THAT(error.what(), HasSubstr("warn, error or balance"));
  }
  std::filesystem::remove_all(dir);
}

TEST(PublishedUrdf, MeshWarningsAreOneLineWithAllNamesOnRequest) {
  std::string xml = "<robot name=\"meshes\">\n" + link("base", 0.1, 0.1, 0.1, true);
  std::string parent = "base";
  for (int k = 0; k < 8; ++k) {
    const std::string name = "l" + std::to_string(k);
    xml += link(name, 0.1, 0.1, 0.1, true) + joint("j" + std::to_string(k), parent, name);
    parent = name;
  }
  xml += "</robot>";
  (void)load_urdf_string(xml, "meshes.urdf");
  ASSERT_EQ(last_load_warnings().size(), 1u);
  EXPECT_THAT(last_load_warnings()[0],
              HasSubstr("mesh collision geometry is not loaded for 9 links"));
  EXPECT_THAT(last_load_warnings()[0], HasSubstr("and 4 more (--verbose lists them)"));
  EXPECT_THAT(last_load_warnings()[0], Not(HasSubstr("l7")));
  LoadOptions verbose;
  verbose.all_warnings = true;
  (void)load_urdf_string(xml, "meshes.urdf", verbose);
  ASSERT_EQ(last_load_warnings().size(), 1u);
  EXPECT_THAT(last_load_warnings()[0], HasSubstr("l6, l7"));
  EXPECT_THAT(last_load_warnings()[0], Not(HasSubstr("more")));
}

TEST(PublishedUrdf, BadMassesAndIndefiniteInertiaStayErrors) {
  const auto robot = [](const std::string& hand) {
    return "<robot name=\"r\">\n" + link("base", 0.1, 0.1, 0.1) + hand +
           joint("j1", "base", "hand") + "</robot>";
  };
  EXPECT_THAT(load_error(robot(link("hand", 0.01, 0.01, 0.01, false, "-1"))),
              HasSubstr("<mass value> must be a number >= 0"));
  EXPECT_THAT(load_error(robot(link("hand", 0.01, 0.01, 0.01, false, "nan"))),
              HasSubstr("<mass value> must be a number >= 0"));
  EXPECT_THAT(load_error(robot(link("hand", 0.01, -0.02, 0.01))),
              HasSubstr("not positive semi-definite"));
  LoadOptions balance;
  balance.inertia = InertiaCheck::balance;
  EXPECT_THAT(load_error(robot(link("hand", 0.01, -0.02, 0.01)), balance),
              HasSubstr("not positive semi-definite"));
}

}  // namespace
}  // namespace mcpc::model
