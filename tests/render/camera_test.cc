#include "common/camera.h"

#include <gtest/gtest.h>

#include <numbers>
#include <opencv2/calib3d.hpp>
#include <random>

#include "common/atomic_file.h"
#include "common/error.h"

namespace guidepath {
namespace {

const std::string kData = GUIDEPATH_SOURCE_DIR "/tests/data/cameras/";

void expect_sample(const Camera& c) {
  EXPECT_EQ(c.width, 1280);
  EXPECT_EQ(c.height, 720);
  EXPECT_DOUBLE_EQ(c.fx, 905.5);
  EXPECT_DOUBLE_EQ(c.fy, 903.75);
  EXPECT_DOUBLE_EQ(c.cx, 641.25);
  EXPECT_DOUBLE_EQ(c.cy, 358.5);
  EXPECT_DOUBLE_EQ(c.dist[0], -0.21);
  EXPECT_DOUBLE_EQ(c.dist[1], 0.045);
  EXPECT_DOUBLE_EQ(c.dist[2], 0.0012);
  EXPECT_DOUBLE_EQ(c.dist[3], -0.0008);
  EXPECT_DOUBLE_EQ(c.dist[4], 0.002);
}

TEST(CameraFiles, EveryFormatReadsTheSameCamera) {
  const Camera j = read_camera(kData + "camera.json");
  expect_sample(j);
  ASSERT_TRUE(j.mount.has_value());
  EXPECT_DOUBLE_EQ(j.mount->height_mm, 400);
  expect_sample(read_camera(kData + "opencv.yaml"));
  expect_sample(read_camera(kData + "opencv.xml"));
  expect_sample(read_camera(kData + "ros_camera_info.yaml"));
}

TEST(CameraFiles, BadFilesAreInputErrors) {
  EXPECT_THROW(read_camera(kData + "garbage.txt"), InputError);
  EXPECT_THROW(read_camera(kData + "missing.json"), InputError);
  try {
    read_camera(kData + "garbage.txt");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("garbage.txt: not a camera file"), std::string::npos) << e.what();
  }
}

// Distortion agrees with OpenCV both ways within 0.01 px.
// Files the fuzzer (fuzz/fuzz_readers.cc) found crashing the readers: a
// garbled matrix size (OpenCV allocated gigabytes), data that does not fill
// the matrix, sizes beyond an int, a file OpenCV's parser throws a standard
// exception on.
TEST(CameraFiles, FuzzerFindsAreInputErrors) {
  const std::string dir = testing::TempDir();
  const std::string good = read_text_file(kData + "opencv.yaml");
  auto expect_input_error = [&](const std::string& name, const std::string& text, const std::string& part) {
    const std::string path = dir + "/" + name;
    write_file_atomic(path, text);
    try {
      read_camera(path);
      ADD_FAILURE() << name << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << name << ": " << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << name << ": " << e.what();
    }
  };
  std::string rows = good;
  rows.replace(rows.find("rows: 3"), 7, "rows: h");
  expect_input_error("rows.yaml", rows, "rows and cols must be whole numbers");
  std::string big = good;
  big.replace(big.find("rows: 3"), 7, "rows: 300000");
  expect_input_error("big.yaml", big, "is not a calibration matrix");
  std::string short_data = good;
  short_data.replace(short_data.find("cols: 3"), 7, "cols: 4");
  expect_input_error("short.yaml", short_data, "data must hold rows x cols = 12 numbers");
  expect_input_error("wide.json", R"({"format": "guidepath-camera/1", "width": 1e30, "height": 720, "fx": 900, "fy": 900})", "width: expected a whole number of pixels");
  expect_input_error("ros.yaml", "image_width: 7.2e48\nimage_height: 720\ncamera_matrix:\n  data: [1,0,0,0,1,0,0,0,1]\n", "image_width: expected a whole number");
  // A number beyond a double (nlohmann's out_of_range escaped the JSON
  // reader) and NUL bytes in an XML tag (OpenCV 4.6's parser read past its
  // buffer: a segmentation fault).
  expect_input_error("huge.json", "{\n  \"format\": \"guidepath-camera/2\",\n  \"width\": 1037e387129003634391\n}", "huge.json:3:12: invalid JSON: the number 1037e387129003634391 is too large");
  expect_input_error("nul.xml", std::string("<?xml versmon=") + std::string(40, '\0') + "\"1.<camera_matrix type_id[=\"open cv-matr" + std::string(40, '\0') + "ix",
                     "nul.xml:1:15: a control character (byte 0x00)");
}

TEST(CameraModel, DistortionRoundTripsThroughOpenCV) {
  const Camera c = read_camera(kData + "opencv.yaml");
  const cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const cv::Mat D(1, 5, CV_64F, const_cast<double*>(c.dist.data()));
  std::vector<cv::Point2d> pixels;
  for (int v = 0; v < c.height; v += 40)
    for (int u = 0; u < c.width; u += 40) pixels.emplace_back(u, v);
  std::vector<cv::Point2d> cv_norm;
  cv::undistortPoints(pixels, cv_norm, K, D, cv::noArray(), cv::noArray(), cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  double worst = 0;
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    double x, y;
    c.normalized_from_pixel(pixels[k].x, pixels[k].y, x, y);
    worst = std::max(worst, std::hypot((x - cv_norm[k].x) * c.fx, (y - cv_norm[k].y) * c.fy));
    // And back to the pixel through our model.
    double u, v;
    c.pixel_from_normalized(x, y, u, v);
    ASSERT_NEAR(u, pixels[k].x, 1e-6);
    ASSERT_NEAR(v, pixels[k].y, 1e-6);
  }
  EXPECT_LT(worst, 0.01);
  // Forward model equals cv::projectPoints.
  std::vector<cv::Point3d> pts;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-0.6, 0.6);
  for (int k = 0; k < 200; ++k) pts.emplace_back(U(rng), U(rng) * 0.6, 1.0);
  std::vector<cv::Point2d> proj;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, proj);
  for (std::size_t k = 0; k < pts.size(); ++k) {
    double u, v;
    c.pixel_from_normalized(pts[k].x, pts[k].y, u, v);
    ASSERT_NEAR(u, proj[k].x, 1e-9);
    ASSERT_NEAR(v, proj[k].y, 1e-9);
  }
}

TEST(CameraModel, FrameConventions) {
  // Straight down, heading 0: image up (-y) is plant +x, image right is plant -y.
  const CameraFrame f(CameraPose{0, 0, 100, 0, 90, 0});
  double out[3];
  const double ahead[3] = {10, 0, 0};
  f.cam_from_plant(ahead, out);
  EXPECT_NEAR(out[0], 0, 1e-12);
  EXPECT_LT(out[1], 0);  // up in the image
  EXPECT_NEAR(out[2], 100, 1e-12);
  const double right[3] = {0, -10, 0};
  f.cam_from_plant(right, out);
  EXPECT_GT(out[0], 0);
  // Pitched 40 degrees below the horizontal: the optical axis meets the floor
  // at h / tan(40) ahead.
  const CameraFrame g(CameraPose{0, 0, 400, 0, 40, 0});
  const double z[3] = {0, 0, 1};
  double d[3];
  g.plant_dir_from_cam(z, d);
  EXPECT_NEAR(-400 / d[2] * d[0], 400 / std::tan(40 * 3.14159265358979 / 180), 1e-9);
}

}  // namespace
}  // namespace guidepath

TEST(CameraPose, FromFrameInvertsTheFrame) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int t = 0; t < 2000; ++t) {
    guidepath::CameraPose p;
    p.x_mm = 1000 * U(rng);
    p.y_mm = 1000 * U(rng);
    p.z_mm = 500 + 400 * U(rng);
    p.heading_deg = 180 * U(rng);
    p.pitch_deg = t % 100 == 0 ? 90 : 89.9 * U(rng);
    p.roll_deg = t % 100 == 0 ? 0 : 179 * U(rng);
    const guidepath::CameraFrame F(p);
    const guidepath::CameraPose q = guidepath::pose_from_frame(F.R, F.C);
    const guidepath::CameraFrame G(q);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) ASSERT_NEAR(F.R[a][b], G.R[a][b], 1e-9) << t;
    EXPECT_DOUBLE_EQ(q.z_mm, p.z_mm);
  }
}

// SPEC §4's angles near straight down: a camera 0.1 degree off nadir, tilted
// any way, reports the image's up direction as its heading and roll near 0
// (pose_from_frame splits the turn between them at random there); farther
// off nadir reported_pose is pose_from_frame.
TEST(CameraFrame, ReportedPoseNearNadirTakesTheImagesUpDirection) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int t = 0; t < 200; ++t) {
    guidepath::CameraPose p;
    p.z_mm = 100;
    p.heading_deg = 180 * U(rng);
    p.pitch_deg = 90;
    const guidepath::CameraFrame F(p);
    // Tilt by 0.1 degree about a random horizontal axis.
    const double a = std::numbers::pi * U(rng), tilt = 0.1 * std::numbers::pi / 180;
    cv::Matx33d Q;
    cv::Rodrigues(cv::Vec3d(std::cos(a), std::sin(a), 0) * tilt, Q);
    double R[3][3];
    for (int r = 0; r < 3; ++r) {
      const cv::Vec3d row = Q * cv::Vec3d(F.R[r][0], F.R[r][1], F.R[r][2]);
      for (int c = 0; c < 3; ++c) R[r][c] = row[c];
    }
    const guidepath::CameraPose q = guidepath::reported_pose(R, F.C);
    EXPECT_NEAR(std::remainder(q.heading_deg - p.heading_deg, 360.0), 0, 0.15) << t;
    EXPECT_NEAR(q.roll_deg, 0, 0.15) << t;
    EXPECT_NEAR(q.pitch_deg, 90, 0.11) << t;
  }
  guidepath::CameraPose p;
  p.z_mm = 400;
  p.heading_deg = 30;
  p.pitch_deg = 40;
  p.roll_deg = 3;
  const guidepath::CameraFrame F(p);
  const guidepath::CameraPose q = guidepath::reported_pose(F.R, F.C), r = guidepath::pose_from_frame(F.R, F.C);
  EXPECT_DOUBLE_EQ(q.heading_deg, r.heading_deg);
  EXPECT_DOUBLE_EQ(q.roll_deg, r.roll_deg);
}
