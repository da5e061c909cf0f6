#include "src/sim/image_io.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "src/common/error.h"

namespace aos::sim {

namespace {

std::vector<std::uint8_t> encode(const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 3};
  AOS_DEMAND(cv::imencode(".png", image, bytes, params));
  return bytes;
}

}  // namespace

std::vector<std::uint8_t> encode_rgb_png(std::span<const std::uint8_t> rgb, int width, int height) {
  AOS_DEMAND(rgb.size() == static_cast<size_t>(3 * width * height));
  cv::Mat image(height, width, CV_8UC3);
  for (int i = 0; i < width * height; ++i) {  // OpenCV stores B G R
    image.data[3 * i] = rgb[3 * i + 2];
    image.data[3 * i + 1] = rgb[3 * i + 1];
    image.data[3 * i + 2] = rgb[3 * i];
  }
  return encode(image);
}

std::vector<std::uint8_t> encode_depth_png(std::span<const float> depth_m, int width, int height) {
  AOS_DEMAND(depth_m.size() == static_cast<size_t>(width * height));
  cv::Mat image(height, width, CV_16UC1);
  auto* out = reinterpret_cast<std::uint16_t*>(image.data);
  for (int i = 0; i < width * height; ++i) {
    out[i] = static_cast<std::uint16_t>(std::clamp(std::lround(depth_m[i] * 1000.0f), 0L, 65535L));
  }
  return encode(image);
}

std::vector<std::uint8_t> encode_instance_png(std::span<const std::uint16_t> ids, int width, int height) {
  AOS_DEMAND(ids.size() == static_cast<size_t>(width * height));
  cv::Mat image(height, width, CV_16UC1);
  std::copy(ids.begin(), ids.end(), reinterpret_cast<std::uint16_t*>(image.data));
  return encode(image);
}

TopdownMap draw_topdown(const Scene& scene, const std::vector<AgentPose>& path, double hfov_deg, int ppm) {
  const Eigen::AlignedBox2d plan = geometry::polygon_bounds(scene.room.floor);
  const double x0 = plan.min().x(), z0 = plan.min().y(), x1 = plan.max().x(), z1 = plan.max().y();
  const double margin = 0.3;
  const int w = static_cast<int>((x1 - x0 + 2 * margin) * ppm), h = static_cast<int>((z1 - z0 + 2 * margin) * ppm);
  TopdownMap map;
  map.width = w, map.height = h, map.x0 = x0 - margin, map.z0 = z0 - margin, map.pixels_per_metre = ppm;
  map.bgr.assign(static_cast<size_t>(3 * w * h), 0);
  cv::Mat image(h, w, CV_8UC3, map.bgr.data());
  image.setTo(cv::Scalar(60, 60, 60));
  auto px = [&](double x, double z) {
    return cv::Point(static_cast<int>(std::lround((x - x0 + margin) * ppm)),
                     static_cast<int>(std::lround((z - z0 + margin) * ppm)));
  };
  std::vector<cv::Point> floor;
  for (const auto& p : scene.room.floor) floor.push_back(px(p.x(), p.y()));
  cv::fillPoly(image, std::vector<std::vector<cv::Point>>{floor}, cv::Scalar(225, 230, 235), cv::LINE_AA);
  cv::polylines(image, std::vector<std::vector<cv::Point>>{floor}, true, cv::Scalar(30, 30, 30), 3, cv::LINE_AA);
  auto draw_box = [&](const geometry::OrientedBox& box, const cv::Scalar& fill, const cv::Scalar& edge, int thick) {
    const auto c = box.corners();
    std::vector<cv::Point> poly = {px(c[0].x(), c[0].z()), px(c[1].x(), c[1].z()), px(c[5].x(), c[5].z()),
                                   px(c[4].x(), c[4].z())};
    cv::fillConvexPoly(image, poly, fill, cv::LINE_AA);
    cv::polylines(image, std::vector<std::vector<cv::Point>>{poly}, true, edge, thick, cv::LINE_AA);
  };
  // Furniture first (large, light), then small objects, then the target on top.
  for (const SceneObject& o : scene.objects) {
    const bool structure = o.category <= Category::kWindow;
    if (structure || o.support != 0 || o.category >= Category::kBox) continue;
    const cv::Scalar fill = o.category == Category::kRug ? cv::Scalar(200, 215, 215) : cv::Scalar(150, 165, 180);
    draw_box(o.box, fill, cv::Scalar(90, 100, 110), 1);
  }
  for (const SceneObject& o : scene.objects) {
    if (o.category < Category::kBox || o.instance_id == scene.target_instance) continue;
    draw_box(o.box, cv::Scalar(110, 160, 90), cv::Scalar(60, 100, 50), 1);
  }
  const SceneObject& target = scene.object(scene.target_instance);
  draw_box(target.box, cv::Scalar(40, 40, 230), cv::Scalar(0, 0, 140), 2);
  cv::circle(image, px(target.box.center.x(), target.box.center.z()), ppm / 3, cv::Scalar(0, 0, 200), 2, cv::LINE_AA);
  // Path and view cone.
  for (size_t i = 1; i < path.size(); ++i) {
    cv::line(image, px(path[i - 1].x, path[i - 1].z), px(path[i].x, path[i].z), cv::Scalar(200, 120, 0), 2, cv::LINE_AA);
  }
  if (!path.empty()) {
    const AgentPose& last = path.back();
    const double yaw = last.yaw_deg * 3.14159265358979323846 / 180.0, half = hfov_deg * 3.14159265358979323846 / 360.0;
    const double reach = 1.5;
    const cv::Point eye = px(last.x, last.z);
    const cv::Point left = px(last.x + reach * std::sin(yaw + half), last.z + reach * std::cos(yaw + half));
    const cv::Point right = px(last.x + reach * std::sin(yaw - half), last.z + reach * std::cos(yaw - half));
    cv::line(image, eye, left, cv::Scalar(230, 150, 0), 1, cv::LINE_AA);
    cv::line(image, eye, right, cv::Scalar(230, 150, 0), 1, cv::LINE_AA);
    cv::circle(image, px(path.front().x, path.front().z), ppm / 8, cv::Scalar(0, 160, 0), -1, cv::LINE_AA);
    cv::circle(image, eye, static_cast<int>(0.2 * ppm), cv::Scalar(230, 120, 0), 2, cv::LINE_AA);
  }
  return map;
}

std::vector<std::uint8_t> encode_topdown_png(const Scene& scene, const std::vector<AgentPose>& path,
                                             double hfov_deg, int ppm) {
  TopdownMap map = draw_topdown(scene, path, hfov_deg, ppm);
  return encode(cv::Mat(map.height, map.width, CV_8UC3, map.bgr.data()));
}

std::string scene_json(const Scene& scene) {
  nlohmann::ordered_json j;
  j["room"] = scene.spec.room;
  j["seed"] = scene.spec.seed;
  j["target"] = std::string(category_name(scene.spec.target));
  j["target_instance"] = scene.target_instance;
  j["objects"] = nlohmann::ordered_json::array();
  for (const SceneObject& o : scene.objects) {
    nlohmann::ordered_json e;
    e["instance_id"] = o.instance_id;
    e["category"] = std::string(category_name(o.category));
    e["center"] = {o.box.center.x(), o.box.center.y(), o.box.center.z()};
    e["size"] = {o.box.size.x(), o.box.size.y(), o.box.size.z()};
    e["yaw"] = o.yaw_rad;
    e["support"] = o.support;
    j["objects"].push_back(e);
  }
  return j.dump(1) + "\n";
}

std::string pose_json_line(int step, const std::string& action, const AgentPose& pose, double camera_height_m,
                           bool collided, bool failed) {
  nlohmann::ordered_json j;
  j["step"] = step;
  j["action"] = action;
  j["x"] = pose.x;
  j["y"] = camera_height_m;
  j["z"] = pose.z;
  j["yaw_deg"] = pose.yaw_deg;
  j["horizon_deg"] = pose.horizon_deg;
  j["collided"] = collided;
  j["failed"] = failed;
  return j.dump();
}

}  // namespace aos::sim
