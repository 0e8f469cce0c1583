#include "mcpc/collision/geometry.hpp"

#include <algorithm>
#include <utility>

#include "mcpc/model/error.hpp"

namespace mcpc::collision {

std::vector<BodyShape> body_shapes(const model::Model& model) {
  std::vector<BodyShape> out;
  out.reserve(model.shapes.size());
  for (const model::CollisionShape& s : model.shapes) {
    BodyShape shape;
    shape.body = s.body;
    shape.link_name = s.link_name;
    shape.body_R_shape = s.body_R_shape;
    shape.body_p_shape = s.body_p_shape;
    switch (s.type) {
      case model::ShapeType::box:
        shape.shape = Shape::box(s.size);
        break;
      case model::ShapeType::sphere:
        shape.shape = Shape::sphere(s.size(0));
        break;
      case model::ShapeType::capsule:
        shape.shape = Shape::capsule(s.size(0), s.size(1));
        break;
      case model::ShapeType::cylinder:
        throw model::ModelError(model.source + ": link '" + s.link_name +
                                "' has a cylinder collision shape, which has no closed-form "
                                "distance; list the link under `capsules:` in the robot YAML or "
                                "use a box");
    }
    out.push_back(shape);
  }
  return out;
}

std::vector<ShapePair> self_collision_pairs(const model::Robot& robot,
                                            const std::vector<BodyShape>& shapes) {
  const model::Model& model = robot.model;
  std::vector<std::pair<int, int>> excluded;
  for (const auto& [first, second] : robot.self_collision_exclude) {
    const int a = model.frames[static_cast<std::size_t>(model.require_frame(first))].body;
    const int b = model.frames[static_cast<std::size_t>(model.require_frame(second))].body;
    excluded.emplace_back(std::min(a, b), std::max(a, b));
  }
  std::vector<ShapePair> out;
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    for (std::size_t j = i + 1; j < shapes.size(); ++j) {
      const int a = std::min(shapes[i].body, shapes[j].body);
      const int b = std::max(shapes[i].body, shapes[j].body);
      if (a == b) continue;
      if (model.bodies[static_cast<std::size_t>(b)].parent == a) continue;  // joined by a joint
      if (std::find(excluded.begin(), excluded.end(), std::make_pair(a, b)) != excluded.end()) {
        continue;
      }
      out.push_back(
          {static_cast<int>(i), static_cast<int>(j), robot.self_collision_safety_distance});
    }
  }
  return out;
}

}  // namespace mcpc::collision
