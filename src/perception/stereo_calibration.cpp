#include "vtb/perception/stereo_calibration.hpp"

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/output_path.hpp"

namespace vtb::perception {
namespace {

// One file's cv::FileStorage, read from memory (the file noted as an input), and its name for
// messages.
struct Storage {
  std::string name;
  cv::FileStorage fs;

  explicit Storage(const std::filesystem::path& path, std::string_view what) : name(path.string()) {
    const std::string text = read_input_file(path, what);
    try {
      fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    } catch (const cv::Exception& e) {
      throw InputError(fmt::format("not a readable OpenCV YAML/XML file: {}", e.msg), SourceLocation{name});
    }
    if (!fs.isOpened()) throw InputError("not a readable OpenCV YAML/XML file", SourceLocation{name});
  }

  [[noreturn]] void fail(std::string_view key, std::string_view what) const {
    throw InputError(fmt::format("'{}' {}", key, what), SourceLocation{name});
  }
  [[nodiscard]] cv::FileNode node(std::string_view key) const {
    cv::FileNode n = fs[std::string(key)];
    if (n.empty() || n.isNone()) fail(key, "is missing");
    return n;
  }
  [[nodiscard]] bool has(std::string_view key) const {
    const cv::FileNode n = fs[std::string(key)];
    return !n.empty() && !n.isNone();
  }
  [[nodiscard]] std::string text(std::string_view key) const {
    const cv::FileNode n = node(key);
    if (!n.isString()) fail(key, "is not a string");
    return n.string();
  }
  [[nodiscard]] double number(const cv::FileNode& n, std::string_view key) const {
    if (!n.isReal() && !n.isInt()) fail(key, "holds a value that is not a number");
    const double v = n.real();
    if (!std::isfinite(v)) fail(key, "holds a value that is not finite");
    return v;
  }
  /// A flow sequence of numbers ([a, b, ...]) of `count` entries (0 = any).
  [[nodiscard]] std::vector<double> numbers(std::string_view key, std::size_t count) const {
    const cv::FileNode n = node(key);
    if (!n.isSeq()) fail(key, "is not a list of numbers");
    std::vector<double> v;
    for (const auto& e : n) v.push_back(number(e, key));
    if (count != 0 && v.size() != count) fail(key, fmt::format("has {} numbers (expected {})", v.size(), count));
    return v;
  }
  /// A matrix: an opencv-matrix or a mapping {rows, cols, data}; `rows` x `cols` (0 = any).
  [[nodiscard]] cv::Mat matrix(std::string_view key, int rows, int cols) const {
    const cv::FileNode n = node(key);
    cv::Mat m;
    try {
      if (n.isMap() && !n["data"].empty() && n["dt"].empty()) {  // EuRoC: {cols, rows, data} without a type
        const int r = static_cast<int>(number(n["rows"], fmt::format("{}.rows", key)));
        const int c = static_cast<int>(number(n["cols"], fmt::format("{}.cols", key)));
        std::vector<double> d;
        for (const auto& e : n["data"]) d.push_back(number(e, fmt::format("{}.data", key)));
        if (r <= 0 || c <= 0 || d.size() != static_cast<std::size_t>(r) * static_cast<std::size_t>(c))
          fail(key, fmt::format("has {} data values for {} x {}", d.size(), r, c));
        m = cv::Mat(d, true).reshape(1, r);
      } else {
        n >> m;
      }
    } catch (const cv::Exception& e) {
      fail(key, fmt::format("is not a matrix ({})", e.msg));
    }
    if (m.empty()) fail(key, "is not a matrix");
    m.convertTo(m, CV_64F);
    if ((rows != 0 && m.rows != rows) || (cols != 0 && m.cols != cols))
      fail(key, fmt::format("is {} x {} (expected {} x {})", m.rows, m.cols, rows, cols == 0 ? m.cols : cols));
    for (int i = 0; i < m.rows; ++i)
      for (int j = 0; j < m.cols; ++j)
        if (!std::isfinite(m.at<double>(i, j))) fail(key, "holds a value that is not finite");
    return m;
  }
};

void check_camera(const PinholeCamera& c, const Storage& s, std::string_view key) {
  if (c.width == 0 || c.height == 0) s.fail(key, "gives an empty image size");
  if (!(c.fx > 0.0) || !(c.fy > 0.0)) s.fail(key, "gives a focal length that is not positive");
}

std::uint32_t pixels(double v, const Storage& s, std::string_view key) {
  if (!(v >= 1.0 && v <= 1e6) || v != std::floor(v)) s.fail(key, fmt::format("= {} is not an image size in pixels", v));
  return static_cast<std::uint32_t>(v);
}

Isometry3 isometry(const cv::Mat& R, const cv::Mat& t) {
  Isometry3 T = Isometry3::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) T.linear()(i, j) = R.at<double>(i, j);
    T.translation()(i) = t.at<double>(i);
  }
  return T;
}

void check_rotation(const Mat3& R, const Storage& s, std::string_view key) {
  if ((R.transpose() * R - Mat3::Identity()).norm() > 1e-3 || R.determinant() < 0.0)
    s.fail(key, "is not a rotation (R^T R != I within 1e-3, or a reflection)");
}

// EuRoC: one camera's sensor.yaml and its pose in the body frame.
PinholeCamera euroc_camera(const Storage& s, Isometry3& T_body_camera) {
  if (s.has("camera_model") && s.text("camera_model") != "pinhole")
    s.fail("camera_model", fmt::format("is '{}' (only pinhole is read)", s.text("camera_model")));
  if (s.has("distortion_model") && s.text("distortion_model") != "radial-tangential")
    s.fail("distortion_model", fmt::format("is '{}' (only radial-tangential is read)", s.text("distortion_model")));
  PinholeCamera c;
  const auto k = s.numbers("intrinsics", 4);
  c.fx = k[0], c.fy = k[1], c.cx = k[2], c.cy = k[3];
  const auto res = s.numbers("resolution", 2);
  c.width = pixels(res[0], s, "resolution");
  c.height = pixels(res[1], s, "resolution");
  const auto d = s.numbers("distortion_coefficients", 0);
  if (d.size() < 4 || d.size() > 5) s.fail("distortion_coefficients", fmt::format("has {} numbers (expected 4 or 5)", d.size()));
  for (std::size_t i = 0; i < d.size(); ++i) c.distortion[i] = d[i];
  check_camera(c, s, "intrinsics");
  const cv::Mat T = s.matrix("T_BS", 4, 4);
  T_body_camera = isometry(T(cv::Rect(0, 0, 3, 3)), T(cv::Rect(3, 0, 1, 3)));
  check_rotation(T_body_camera.linear(), s, "T_BS");
  return c;
}

// OpenCV: camera matrix `mk` and distortion `dk` with the image size.
PinholeCamera opencv_camera(const Storage& s, std::string_view mk, std::string_view dk, std::uint32_t w, std::uint32_t h) {
  const cv::Mat M = s.matrix(mk, 3, 3);
  PinholeCamera c;
  c.width = w, c.height = h;
  c.fx = M.at<double>(0, 0), c.fy = M.at<double>(1, 1), c.cx = M.at<double>(0, 2), c.cy = M.at<double>(1, 2);
  if (M.at<double>(0, 1) != 0.0) s.fail(mk, "has a skew term (not read: it must be 0)");
  const cv::Mat D = s.matrix(dk, 0, 0).reshape(1, 1);
  if (D.cols < 4) s.fail(dk, fmt::format("has {} coefficients (expected at least k1, k2, p1, p2)", D.cols));
  for (int i = 0; i < D.cols; ++i) {
    if (i < 5) {
      c.distortion[static_cast<std::size_t>(i)] = D.at<double>(0, i);
    } else if (D.at<double>(0, i) != 0.0) {
      s.fail(dk, fmt::format("coefficient {} is {} (only k1, k2, p1, p2, k3 are read; the rational and thin-prism terms must be 0)",
                             i + 1, D.at<double>(0, i)));
    }
  }
  check_camera(c, s, mk);
  return c;
}

}  // namespace

StereoCalibration read_euroc_stereo(const std::filesystem::path& left_yaml, const std::filesystem::path& right_yaml) {
  const Storage left(left_yaml, "camera calibration"), right(right_yaml, "camera calibration");
  Isometry3 T_body_left, T_body_right;
  StereoCalibration c;
  c.left = euroc_camera(left, T_body_left);
  c.right = euroc_camera(right, T_body_right);
  c.T_left_right = T_body_left.inverse() * T_body_right;
  if (c.baseline_m() <= 0.0) right.fail("T_BS", "puts the right camera where the left one is (no baseline)");
  return c;
}

StereoCalibration read_stereo_calibration(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_directory(path, ec)) return read_opencv_stereo(path);
  const std::filesystem::path left = path / "cam0" / "sensor.yaml";
  const std::filesystem::path right = path / "cam1" / "sensor.yaml";
  if (!std::filesystem::exists(left, ec) || !std::filesystem::exists(right, ec)) {
    throw InputError("a calibration folder must hold cam0/sensor.yaml and cam1/sensor.yaml (EuRoC's mav0)",
                     SourceLocation{path.string()}, "give the mav0 folder or an OpenCV stereo .yml/.xml file");
  }
  return read_euroc_stereo(left, right);
}

StereoCalibration read_opencv_stereo(const std::filesystem::path& file) {
  const Storage s(file, "stereo calibration");
  std::uint32_t w = 0, h = 0;
  if (s.has("image_width") || s.has("image_height")) {
    w = pixels(s.number(s.node("image_width"), "image_width"), s, "image_width");
    h = pixels(s.number(s.node("image_height"), "image_height"), s, "image_height");
  } else if (s.has("image_size")) {
    const auto size = s.numbers("image_size", 2);
    w = pixels(size[0], s, "image_size");
    h = pixels(size[1], s, "image_size");
  } else if (s.has("width") || s.has("height")) {
    w = pixels(s.number(s.node("width"), "width"), s, "width");
    h = pixels(s.number(s.node("height"), "height"), s, "height");
  } else {
    s.fail("image_width", "is missing (give image_width and image_height, or image_size: [w, h])");
  }
  StereoCalibration c;
  c.left = opencv_camera(s, "M1", "D1", w, h);
  c.right = opencv_camera(s, "M2", "D2", w, h);
  const cv::Mat R = s.matrix("R", 3, 3);
  cv::Mat T = s.matrix("T", 0, 0);
  if (T.total() != 3) s.fail("T", fmt::format("has {} numbers (expected 3)", T.total()));
  T = T.reshape(1, 3);
  const Isometry3 T_right_left = isometry(R, T);  // x_right = R x_left + T
  check_rotation(T_right_left.linear(), s, "R");
  c.T_left_right = T_right_left.inverse();
  if (c.baseline_m() <= 0.0) s.fail("T", "is zero (no baseline)");
  return c;
}

OpenCvStereo to_opencv(const StereoCalibration& c) {
  const auto camera_matrix = [](const PinholeCamera& p) {
    return cv::Mat((cv::Mat_<double>(3, 3) << p.fx, 0.0, p.cx, 0.0, p.fy, p.cy, 0.0, 0.0, 1.0));
  };
  const auto distortion = [](const PinholeCamera& p) {
    cv::Mat d(1, 5, CV_64F);
    for (int i = 0; i < 5; ++i) d.at<double>(0, i) = p.distortion[static_cast<std::size_t>(i)];
    return d;
  };
  OpenCvStereo o{camera_matrix(c.left), distortion(c.left), camera_matrix(c.right), distortion(c.right),
                 cv::Mat(3, 3, CV_64F), cv::Mat(3, 1, CV_64F)};
  const Isometry3 T_right_left = c.T_left_right.inverse();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) o.R.at<double>(i, j) = T_right_left.linear()(i, j);
    o.T.at<double>(i) = T_right_left.translation()(i);
  }
  return o;
}

void write_opencv_stereo(const StereoCalibration& c, const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  const bool xml = ext == ".xml";
  cv::FileStorage fs(xml ? ".xml" : ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  if (c.left.width != c.right.width || c.left.height != c.right.height)
    throw InputError("write_opencv_stereo: OpenCV's stereo file has one image size; the cameras differ");
  fs << "image_width" << static_cast<int>(c.left.width) << "image_height" << static_cast<int>(c.left.height);
  const OpenCvStereo o = to_opencv(c);
  fs << "M1" << o.K1 << "D1" << o.D1 << "M2" << o.K2 << "D2" << o.D2 << "R" << o.R << "T" << o.T;
  const std::string text = fs.releaseAndGetString();
  OutputFile out(file, "stereo calibration");
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    f << text;
    if (!f.flush()) throw RuntimeError(fmt::format("cannot write {}", out.temp_path().string()));
  }
  out.commit();
}

}  // namespace vtb::perception
