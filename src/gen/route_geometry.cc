#include "gen/route_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace guidepath::gen {

double wrap_angle(double a) {
  a = std::fmod(a, 2 * kPi);
  if (a <= -kPi) a += 2 * kPi;
  if (a > kPi) a -= 2 * kPi;
  return a;
}

double wrap_deg(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0) a += 360.0;
  return a - 180.0;
}

Pose2 Piece::pose_at(double u) const {
  if (kind == Kind::line) {
    return {start.x_mm + u * std::cos(start.heading_rad), start.y_mm + u * std::sin(start.heading_rad),
            start.heading_rad};
  }
  // Arc: the point turns about the centre by u / R in the sweep's sense.
  const double k = sweep_rad >= 0 ? 1.0 : -1.0;
  const double phi = start_angle_rad + k * u / radius_mm;
  return {cx_mm + radius_mm * std::cos(phi), cy_mm + radius_mm * std::sin(phi), start.heading_rad + k * u / radius_mm};
}

RouteGeometry::RouteGeometry(std::vector<Piece> pieces) : pieces_(std::move(pieces)) {
  length_ = 0;
  for (auto& p : pieces_) {
    p.s0_mm = length_;
    length_ += p.length_mm;
  }
  if (!pieces_.empty()) {
    const Pose2 a = pieces_.front().start;
    const Pose2 b = pieces_.back().pose_at(pieces_.back().length_mm);
    closed_ = std::hypot(a.x_mm - b.x_mm, a.y_mm - b.y_mm) < 1e-6 && std::abs(wrap_angle(a.heading_rad - b.heading_rad)) < 1e-9;
  }
}

std::size_t RouteGeometry::piece_at(double s) const {
  // Binary search on s0 (pieces are few, but routes with many short
  // segments exist).
  std::size_t lo = 0, hi = pieces_.size();
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (pieces_[mid].s0_mm <= s) lo = mid;
    else hi = mid;
  }
  return lo;
}

Pose2 RouteGeometry::pose_at(double s) const {
  if (pieces_.empty()) return {};
  if (closed_ && length_ > 0) {
    s = std::fmod(s, length_);
    if (s < 0) s += length_;
  }
  s = std::clamp(s, 0.0, length_);
  const Piece& p = pieces_[piece_at(s)];
  Pose2 pose = p.pose_at(std::clamp(s - p.s0_mm, 0.0, p.length_mm));
  pose.heading_rad = wrap_angle(pose.heading_rad);
  return pose;
}

TrackPoint RouteGeometry::project(double x, double y) const {
  TrackPoint best;
  best.distance_mm = std::numeric_limits<double>::infinity();
  for (const Piece& p : pieces_) {
    double u;
    if (p.kind == Piece::Kind::line) {
      const double c = std::cos(p.start.heading_rad), s = std::sin(p.start.heading_rad);
      u = (x - p.start.x_mm) * c + (y - p.start.y_mm) * s;
    } else {
      const double k = p.sweep_rad >= 0 ? 1.0 : -1.0;
      const double phi = std::atan2(y - p.cy_mm, x - p.cx_mm);
      // Angle travelled from the start in the sweep's sense, in [0, 2 pi).
      double d = k * (phi - p.start_angle_rad);
      d = std::fmod(d, 2 * kPi);
      if (d < 0) d += 2 * kPi;
      u = d * p.radius_mm;
      if (u > p.length_mm) {
        // Beyond the end: nearer end of the two.
        const double over = u - p.length_mm;
        const double under = 2 * kPi * p.radius_mm - u;
        u = over < under ? p.length_mm : 0.0;
      }
    }
    u = std::clamp(u, 0.0, p.length_mm);
    const Pose2 q = p.pose_at(u);
    const double dx = x - q.x_mm, dy = y - q.y_mm;
    const double dist = std::hypot(dx, dy);
    if (dist < best.distance_mm) {
      best.distance_mm = dist;
      best.s_mm = p.s0_mm + u;
      best.lateral_mm = -dx * std::sin(q.heading_rad) + dy * std::cos(q.heading_rad);
    }
  }
  return best;
}

TrackPoint RouteGeometry::track_coordinates(double x, double y) const {
  TrackPoint t = project(x, y);
  if (closed_ || pieces_.empty()) return t;
  const bool at_start = t.s_mm <= 0, at_end = t.s_mm >= length_;
  if (!at_start && !at_end) return t;
  const Pose2 e = at_start ? pieces_.front().start : pieces_.back().pose_at(pieces_.back().length_mm);
  const double c = std::cos(e.heading_rad), s = std::sin(e.heading_rad);
  const double along = (x - e.x_mm) * c + (y - e.y_mm) * s;
  if ((at_start && along < 0) || (at_end && along > 0)) {
    t.s_mm = (at_start ? 0.0 : length_) + along;
    t.lateral_mm = -(x - e.x_mm) * s + (y - e.y_mm) * c;
  }
  return t;
}

std::vector<RouteGeometry::Sample> RouteGeometry::polyline(double sagitta, double max_step) const {
  std::vector<Sample> out;
  for (const Piece& p : pieces_) {
    double step = max_step;
    if (p.kind == Piece::Kind::arc) {
      // Chord of sagitta h on radius R: c = 2 sqrt(2 R h - h^2).
      const double chord = 2 * std::sqrt(std::max(0.0, 2 * p.radius_mm * sagitta - sagitta * sagitta));
      step = std::min(step, std::max(chord, 1e-3));
    }
    const int n = std::max(1, static_cast<int>(std::ceil(p.length_mm / step)));
    for (int i = (out.empty() ? 0 : 1); i <= n; ++i) {
      const double u = p.length_mm * i / n;
      const Pose2 q = p.pose_at(u);
      out.push_back({p.s0_mm + u, q.x_mm, q.y_mm});
    }
  }
  return out;
}

}  // namespace guidepath::gen
