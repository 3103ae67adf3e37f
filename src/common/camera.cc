#include "common/camera.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/json_file.h"

namespace guidepath {

namespace {
double rad(double d) { return d * std::numbers::pi / 180.0; }
}  // namespace

bool Camera::distorted() const {
  for (double d : dist)
    if (d != 0) return true;
  return false;
}

void Camera::distort(double x, double y, double& xd, double& yd) const {
  const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3], k3 = dist[4];
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
}

void Camera::pixel_from_normalized(double x, double y, double& u, double& v) const {
  double xd = x, yd = y;
  if (distorted()) distort(x, y, xd, yd);
  u = fx * xd + cx;
  v = fy * yd + cy;
}

void Camera::normalized_from_pixel(double u, double v, double& x, double& y) const {
  const double xd = (u - cx) / fx, yd = (v - cy) / fy;
  x = xd;
  y = yd;
  if (!distorted()) return;
  const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3], k3 = dist[4];
  for (int it = 0; it < 20; ++it) {  // OpenCV's iteration
    const double r2 = x * x + y * y;
    const double icdist = 1 / (1 + r2 * (k1 + r2 * (k2 + r2 * k3)));
    const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    x = (xd - dx) * icdist;
    y = (yd - dy) * icdist;
  }
  for (int it = 0; it < 5; ++it) {  // Newton on distort(x, y) = (xd, yd)
    double fx0, fy0, fxa, fya, fxb, fyb;
    const double h = 1e-7;
    distort(x, y, fx0, fy0);
    const double ex = fx0 - xd, ey = fy0 - yd;
    if (std::abs(ex) * fx < 1e-10 && std::abs(ey) * fy < 1e-10) break;
    distort(x + h, y, fxa, fya);
    distort(x, y + h, fxb, fyb);
    const double a = (fxa - fx0) / h, b = (fxb - fx0) / h, c = (fya - fy0) / h, d = (fyb - fy0) / h;
    const double det = a * d - b * c;
    if (std::abs(det) < 1e-12) break;
    x -= (d * ex - b * ey) / det;
    y -= (-c * ex + a * ey) / det;
  }
}

void Camera::check() const {
  const std::string w = source.empty() ? "camera" : source;
  if (width <= 0 || height <= 0 || width > 20000 || height > 20000)
    throw_input_error(w, "image size " + std::to_string(width) + "x" + std::to_string(height) + " is not a camera's");
  if (!(fx > 0) || !(fy > 0) || !std::isfinite(fx) || !std::isfinite(fy)) throw_input_error(w, "focal lengths fx, fy must be positive");
  if (!std::isfinite(cx) || !std::isfinite(cy)) throw_input_error(w, "principal point is not finite");
  for (double d : dist)
    if (!std::isfinite(d)) throw_input_error(w, "distortion coefficients must be finite");
  if (mount) {
    if (!(mount->height_mm > 0)) throw_input_error(w + ": mount.height_mm", "must be positive (the camera is above the floor)");
    if (!(mount->pitch_deg > 0 && mount->pitch_deg <= 90)) throw_input_error(w + ": mount.pitch_deg", "must be in (0, 90]: the camera must look down at the floor");
  }
}

namespace {

// An image side from a file: a whole number of pixels in 1..65535 (also
// keeps the double -> int conversion defined).
int image_side(double v, const std::string& where) {
  if (!(v >= 1 && v <= 65535) || v != std::floor(v)) throw_input_error(where, "expected a whole number of pixels in 1..65535");
  return static_cast<int>(v);
}

Camera camera_from_json(const nlohmann::json& j, const std::string& file) {
  expect_format(j, "guidepath-camera/1", file);
  Camera c;
  c.source = file;
  c.width = image_side(json_number(j, "width", file), file + ": width");
  c.height = image_side(json_number(j, "height", file), file + ": height");
  c.fx = json_number(j, "fx", file);
  c.fy = json_number(j, "fy", file);
  c.cx = json_number_or(j, "cx", (c.width - 1) / 2.0, file);
  c.cy = json_number_or(j, "cy", (c.height - 1) / 2.0, file);
  if (j.contains("dist")) {
    const auto& d = j["dist"];
    if (!d.is_array() || d.size() > 5 || d.size() < 4) throw_input_error(file + ": dist", "expected [k1, k2, p1, p2, k3] (4 or 5 numbers)");
    for (std::size_t k = 0; k < d.size(); ++k) {
      if (!d[k].is_number()) throw_input_error(file + ": dist[" + std::to_string(k) + "]", "expected a number");
      c.dist[k] = d[k].get<double>();
    }
  }
  if (j.contains("mount")) {
    CameraMount m;
    const std::string w = file + ": mount";
    m.height_mm = json_number(j["mount"], "height_mm", w);
    m.pitch_deg = json_number_or(j["mount"], "pitch_deg", 90, w);
    m.roll_deg = json_number_or(j["mount"], "roll_deg", 0, w);
    c.mount = m;
  }
  return c;
}

// ROS camera_info YAML: a flat subset (key: value, nested `data: [...]`).
Camera camera_from_ros_yaml(const std::string& text, const std::string& file) {
  std::map<std::string, std::string> flat;
  std::istringstream in(text);
  std::string line, parent;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::size_t indent = line.find_first_not_of(' ');
    const auto colon = line.find(':');
    if (colon == std::string::npos) throw_input_error(file + ":" + std::to_string(lineno), "expected 'key: value'");
    std::string key = line.substr(indent, colon - indent);
    std::string value = line.substr(colon + 1);
    value.erase(0, value.find_first_not_of(" \t"));
    value.erase(value.find_last_not_of(" \t\r") + 1);
    if (indent == 0) parent = key;
    const std::string full = indent == 0 ? key : parent + "." + key;
    // Flow lists may continue over several lines.
    if (!value.empty() && value.front() == '[')
      while (value.find(']') == std::string::npos && std::getline(in, line)) {
        ++lineno;
        value += " " + line;
      }
    flat[full] = value;
  }
  auto number = [&](const std::string& key) {
    const auto it = flat.find(key);
    if (it == flat.end()) throw_input_error(file, "ROS camera_info has no '" + key + "'");
    try {
      return std::stod(it->second);
    } catch (const std::exception&) {
      throw_input_error(file + ": " + key, "'" + it->second + "' is not a number");
    }
  };
  auto list = [&](const std::string& key) {
    const auto it = flat.find(key);
    if (it == flat.end()) throw_input_error(file, "ROS camera_info has no '" + key + "'");
    std::string v = it->second;
    for (char& ch : v)
      if (ch == '[' || ch == ']' || ch == ',') ch = ' ';
    std::istringstream s(v);
    std::vector<double> out;
    double x;
    while (s >> x) out.push_back(x);
    return out;
  };
  Camera c;
  c.source = file;
  c.width = image_side(number("image_width"), file + ": image_width");
  c.height = image_side(number("image_height"), file + ": image_height");
  const auto K = list("camera_matrix.data");
  if (K.size() != 9) throw_input_error(file + ": camera_matrix.data", "expected 9 numbers");
  c.fx = K[0];
  c.fy = K[4];
  c.cx = K[2];
  c.cy = K[5];
  const auto D = list("distortion_coefficients.data");
  if (D.size() < 4) throw_input_error(file + ": distortion_coefficients.data", "expected at least 4 numbers (plumb_bob)");
  for (std::size_t k = 0; k < std::min<std::size_t>(5, D.size()); ++k) c.dist[k] = D[k];
  return c;
}

// A calibration matrix node, checked before OpenCV reads it: its reader
// allocates rows x cols from the file as given (a garbled "rows" is a
// multi-gigabyte allocation).
cv::Mat read_small_matrix(const cv::FileNode& n, const std::string& where) {
  if (n.empty() || n.isNone()) return {};
  if (!n.isMap()) throw_input_error(where, "expected an opencv-matrix with rows, cols, dt and data");
  const cv::FileNode r = n["rows"], c = n["cols"], d = n["data"];
  if (!r.isInt() || !c.isInt()) throw_input_error(where, "rows and cols must be whole numbers");
  const int rows = static_cast<int>(r), cols = static_cast<int>(c);
  if (rows < 1 || cols < 1 || rows > 16 || cols > 16) throw_input_error(where, "a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix is not a calibration matrix");
  if (!d.isSeq() || static_cast<int>(d.size()) != rows * cols)
    throw_input_error(where, "data must hold rows x cols = " + std::to_string(rows * cols) + " numbers");
  cv::Mat m;
  n >> m;
  return m;
}

Camera camera_from_opencv(const std::string& path) {
  cv::FileStorage fs;
  bool opened = false;
  // OpenCV's parser throws cv::Exception on most bad files, and standard
  // exceptions (length_error, bad_alloc) on some garbled ones.
  try {
    opened = fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw_input_error(path, "not a valid OpenCV YAML/XML calibration file (" + std::string(e.err) + ")");
  } catch (const std::exception& e) {
    throw_input_error(path, std::string("not a valid OpenCV YAML/XML calibration file (") + e.what() + ")");
  }
  if (!opened) throw_input_error(path, "OpenCV cannot read this calibration file");
  Camera c;
  c.source = path;
  cv::Mat K, D;
  int w = 0, h = 0;
  // OpenCV's readers throw on malformed nodes (a matrix whose data does not
  // fill rows x cols, a string where a number belongs): one message.
  try {
    K = read_small_matrix(fs["camera_matrix"], path + ": camera_matrix");
    D = read_small_matrix(fs["distortion_coefficients"], path + ": distortion_coefficients");
    fs["image_width"] >> w;
    fs["image_height"] >> h;
  } catch (const cv::Exception& e) {
    throw_input_error(path, "a malformed node in this OpenCV calibration file (" + std::string(e.err) + ")");
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw_input_error(path, std::string("a malformed node in this OpenCV calibration file (") + e.what() + ")");
  }
  if (K.empty()) throw_input_error(path, "no camera_matrix");
  if (K.channels() != 1) throw_input_error(path + ": camera_matrix", "expected a one-channel 3x3 matrix");
  if (K.rows != 3 || K.cols != 3) throw_input_error(path + ": camera_matrix", "expected a 3x3 matrix");
  K.convertTo(K, CV_64F);
  c.fx = K.at<double>(0, 0);
  c.fy = K.at<double>(1, 1);
  c.cx = K.at<double>(0, 2);
  c.cy = K.at<double>(1, 2);
  if (!D.empty()) {
    D.convertTo(D, CV_64F);
    D = D.reshape(1, 1);
    for (int k = 0; k < std::min(5, D.cols); ++k) c.dist[static_cast<std::size_t>(k)] = D.at<double>(0, k);
  }
  if (w <= 0 || h <= 0) throw_input_error(path, "no image_width / image_height");
  c.width = w;
  c.height = h;
  return c;
}

}  // namespace

Camera read_camera(const std::string& path) {
  const std::string text = read_text_file(path);
  Camera c;
  const auto first = text.find_first_not_of(" \t\r\n");
  // A calibration file is text. OpenCV 4.6's XML parser reads past the end
  // of its buffer on a NUL byte in a tag (a segmentation fault, found by
  // fuzz_readers), so control characters are refused before it sees them.
  auto is_control = [](char ch) {
    const auto b = static_cast<unsigned char>(ch);
    return b < 0x20 && b != '\t' && b != '\n' && b != '\r' && b != '\f';
  };
  if (first != std::string::npos && text[first] == '{') {
    c = camera_from_json(parse_json_text(text, path), path);
  } else if (const auto control = std::find_if(text.begin(), text.end(), is_control); control != text.end()) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x", static_cast<unsigned char>(*control));
    throw InputError(text_place(text, static_cast<std::size_t>(control - text.begin()), path) + ": a control character (byte " + hex +
                     ") in a calibration file, which is text; is this the right file?");
  } else if (text.find("camera_matrix") != std::string::npos && text.find("%YAML") == std::string::npos &&
             text.find("<?xml") == std::string::npos && text.find("<opencv_storage>") == std::string::npos) {
    c = camera_from_ros_yaml(text, path);
  } else if (text.find("camera_matrix") != std::string::npos) {
    c = camera_from_opencv(path);
  } else {
    throw_input_error(path, "not a camera file: expected camera.json (guidepath-camera/1), OpenCV calibration YAML/XML or ROS camera_info YAML");
  }
  c.check();
  return c;
}

std::string camera_to_json(const Camera& c) {
  nlohmann::json j = {{"format", "guidepath-camera/1"}, {"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy},
                      {"cx", c.cx}, {"cy", c.cy}, {"dist", c.dist}};
  if (c.mount) j["mount"] = {{"height_mm", c.mount->height_mm}, {"pitch_deg", c.mount->pitch_deg}, {"roll_deg", c.mount->roll_deg}};
  return j.dump(1) + "\n";
}

CameraFrame::CameraFrame(const CameraPose& p) {
  const double h = rad(p.heading_deg), th = rad(p.pitch_deg), ph = rad(p.roll_deg);
  const double f[3] = {std::cos(h), std::sin(h), 0};
  const double right[3] = {std::sin(h), -std::cos(h), 0};
  const double up[3] = {0, 0, 1};
  // Optical axis pitched down by th from the forward direction.
  double z[3], x0[3], y0[3];
  for (int k = 0; k < 3; ++k) {
    z[k] = std::cos(th) * f[k] - std::sin(th) * up[k];
    x0[k] = right[k];
  }
  // y = z x x (image down).
  y0[0] = z[1] * x0[2] - z[2] * x0[1];
  y0[1] = z[2] * x0[0] - z[0] * x0[2];
  y0[2] = z[0] * x0[1] - z[1] * x0[0];
  // Roll about the optical axis: positive turns the image axes clockwise as
  // seen looking along the optical axis (scene content turns counter-clockwise in the image).
  for (int k = 0; k < 3; ++k) {
    R[0][k] = std::cos(ph) * x0[k] + std::sin(ph) * y0[k];
    R[1][k] = -std::sin(ph) * x0[k] + std::cos(ph) * y0[k];
    R[2][k] = z[k];
  }
  C[0] = p.x_mm;
  C[1] = p.y_mm;
  C[2] = p.z_mm;
}

CameraPose pose_from_frame(const double R[3][3], const double C[3]) {
  CameraPose p;
  p.x_mm = C[0];
  p.y_mm = C[1];
  p.z_mm = C[2];
  const double* z = R[2];
  const double th = std::asin(std::clamp(-z[2], -1.0, 1.0));  // z = cos(th) forward - sin(th) up
  double h;
  const double horiz = std::hypot(z[0], z[1]);
  if (horiz > 1e-9) h = std::atan2(z[1], z[0]);
  else h = std::atan2(R[0][0], -R[0][1]);  // x = right = (sin h, -cos h)
  const double right[3] = {std::sin(h), -std::cos(h), 0};
  // y0 = z x right
  const double y0[3] = {z[1] * right[2] - z[2] * right[1], z[2] * right[0] - z[0] * right[2], z[0] * right[1] - z[1] * right[0]};
  const double* x = R[0];
  const double ph = std::atan2(x[0] * y0[0] + x[1] * y0[1] + x[2] * y0[2], x[0] * right[0] + x[1] * right[1] + x[2] * right[2]);
  p.heading_deg = h * 180 / std::numbers::pi;
  p.pitch_deg = th * 180 / std::numbers::pi;
  p.roll_deg = ph * 180 / std::numbers::pi;
  return p;
}

CameraPose reported_pose(const double R[3][3], const double C[3]) {
  CameraPose p = pose_from_frame(R, C);
  if (p.pitch_deg >= 90 - kNadirConeDeg) {
    p.heading_deg = std::atan2(-R[1][1], -R[1][0]) * 180 / std::numbers::pi;  // -y, the image's up
    p.roll_deg = -std::asin(std::clamp(R[0][2], -1.0, 1.0)) * 180 / std::numbers::pi;
  }
  return p;
}

void CameraFrame::cam_from_plant(const double p[3], double out[3]) const {
  const double d[3] = {p[0] - C[0], p[1] - C[1], p[2] - C[2]};
  for (int r = 0; r < 3; ++r) out[r] = R[r][0] * d[0] + R[r][1] * d[1] + R[r][2] * d[2];
}

void CameraFrame::plant_dir_from_cam(const double d[3], double out[3]) const {
  for (int k = 0; k < 3; ++k) out[k] = R[0][k] * d[0] + R[1][k] * d[1] + R[2][k] * d[2];
}

}  // namespace guidepath
