// verify, over the drive: per cell the majority of what the frames saw, then
// strip by strip the defect that explains it (missing, reversed, shifted,
// swapped or foreign), then runs of bad cells in otherwise good tape
// (damaged, unreadable, missing).
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/format.h"
#include "verify/verify_impl.h"

namespace guidepath::verify {

namespace {

struct Tally {
  int n[5] = {};
  int ones = 0, zeros = 0;
  std::vector<int> bad_frames;   // frames where it did not read right
  std::vector<float> deltas;     // along-track offsets of the glyph seen there
  int seen() const { return n[0] + n[1] + n[2] + n[3] + n[4]; }
  CellCode majority() const {
    int best = 0;
    for (int k = 1; k < 5; ++k)
      if (n[k] > n[best]) best = k;
    // A defect must be what most frames saw: a tie is not one.
    if (n[0] * 2 >= seen()) return CellCode::ok;
    if (best == 0) {
      best = 1;
      for (int k = 2; k < 5; ++k)
        if (n[k] > n[best]) best = k;
    }
    return static_cast<CellCode>(best);
  }
  int bit() const { return ones > zeros ? 1 : zeros > ones ? 0 : -1; }
};

double median(std::vector<float> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

Report Verifier::report(std::vector<FrameResult> frames) const {
  const Impl& I = *impl_;
  const gen::Layout& layout = I.layout;
  const double pitch = layout.tape.pitch_mm();
  std::sort(frames.begin(), frames.end(), [](const FrameResult& a, const FrameResult& b) { return a.frame < b.frame; });
  Report rep;
  rep.frames = static_cast<int>(frames.size());
  std::map<int, std::size_t> frame_pos;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    rep.frame_names.push_back(frames[k].name);
    rep.frames_with_fix += frames[k].fix;
    frame_pos[frames[k].frame] = k;
  }
  std::vector<Tally> tally(I.cells.size());
  auto at = [&](int route, std::uint64_t index) -> Tally& {
    return tally[I.route_first[static_cast<std::size_t>(route)] + (index - layout.routes[static_cast<std::size_t>(route)].first_index)];
  };
  for (const auto& f : frames) {
    for (const auto& o : f.cells) {
      Tally& t = at(o.route, o.index);
      ++t.n[static_cast<int>(o.code)];
      if (o.bit == 1) ++t.ones;
      if (o.bit == 0) ++t.zeros;
      if (o.code != CellCode::ok && t.bad_frames.size() < 200) t.bad_frames.push_back(f.frame);
    }
    for (const auto& s : f.shifts) {
      Tally& t = at(s.route, s.index);
      if (t.deltas.size() < 64) t.deltas.push_back(static_cast<float>(s.delta_mm));
    }
  }
  const int min_views = I.options.min_views;
  auto bad = [&](const Cell& c) {
    const Tally& t = at(c.route, c.index);
    return c.printed && t.seen() >= min_views && t.majority() != CellCode::ok;
  };
  std::vector<char> claimed(I.cells.size(), 0);  // cells explained by a strip defect
  auto frames_of = [&](int route, std::uint64_t from, std::uint64_t to) {
    std::map<int, int> count;
    for (std::uint64_t i = from; i <= to; ++i)
      for (int f : at(route, i).bad_frames) ++count[f];
    return count;
  };
  auto add = [&](Defect d) {
    const auto count = frames_of(d.route, d.index_from, d.index_to);
    int best = 0;
    for (const auto& [f, c] : count) {
      if (static_cast<int>(d.frames.size()) < I.options.max_frames_listed) d.frames.push_back(f);
      // The thumbnail: the frame that shows most of it.
      if (c > best && frame_pos.count(f) && !frames[frame_pos[f]].thumbnail.empty()) {
        best = c;
        d.thumbnail_frame = f;
      }
    }
    const auto& route = layout.routes[static_cast<std::size_t>(d.route)];
    d.s_from_mm = route.s_of(d.index_from, pitch) - pitch / 2;
    d.s_to_mm = route.s_of(d.index_to, pitch) + pitch / 2;
    for (const auto& s : I.strips.strips)
      if (s.route == d.route && d.index_from <= s.last && d.index_to >= s.first) {
        d.strip = s.number;
        break;
      }
    rep.defects.push_back(d);
  };
  // Majority bits of a strip's cells, in order (-1 unknown).
  auto strip_bits = [&](const gen::Strip& s) {
    std::vector<int> b;
    for (std::uint64_t i = s.first; i <= s.last; ++i) {
      const Tally& t = at(s.route, i);
      b.push_back(t.seen() >= min_views ? t.bit() : -1);
    }
    return b;
  };
  auto layout_bits = [&](const gen::Strip& s) {
    std::vector<int> b;
    for (std::uint64_t i = s.first; i <= s.last; ++i) {
      const Cell& c = I.cell(s.route, i);
      b.push_back(c.printed ? c.bit : -1);
    }
    return b;
  };
  auto agreement = [](const std::vector<int>& a, const std::vector<int>& b, int& n) {
    int agree = 0;
    n = 0;
    for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k)
      if (a[k] >= 0 && b[k] >= 0) {
        ++n;
        agree += a[k] == b[k];
      }
    return n ? static_cast<double>(agree) / n : 0.0;
  };
  for (const auto& s : I.strips.strips) {
    int covered = 0, no_tape = 0, turned = 0, nbad = 0;
    std::vector<float> deltas;
    for (std::uint64_t i = s.first; i <= s.last; ++i) {
      const Cell& c = I.cell(s.route, i);
      const Tally& t = at(s.route, i);
      if (!c.printed || t.seen() < min_views) continue;
      ++covered;
      const CellCode mc = t.majority();
      no_tape += mc == CellCode::no_tape;
      turned += t.n[static_cast<int>(CellCode::turned)] * 2 >= t.seen();
      nbad += mc != CellCode::ok;
      deltas.insert(deltas.end(), t.deltas.begin(), t.deltas.end());
    }
    if (covered == 0) continue;
    Defect d;
    d.route = s.route;
    d.index_from = s.first;
    d.index_to = s.last;
    const std::vector<int> read = strip_bits(s), laid = layout_bits(s);
    std::vector<int> laid_rev(laid.rbegin(), laid.rend());
    int n_fwd = 0, n_rev = 0;
    const double fwd = agreement(read, laid, n_fwd), rev = agreement(read, laid_rev, n_rev);
    const double shift = median(deltas);
    if (no_tape * 5 >= covered * 3) {
      d.type = "missing";
      d.detail = "no tape where strip " + std::to_string(s.number) + " should be";
    } else if (turned >= std::max(1, covered / 5) && n_rev >= 3 && rev >= 0.8 && rev > fwd) {
      d.type = "reversed";
      d.detail = "strip " + std::to_string(s.number) + " laid the wrong way round (" + std::to_string(turned) + " E glyphs point backwards; the bits read backwards match)";
    } else if (deltas.size() >= 3 && std::abs(shift) > I.options.shift_tolerance_mm) {
      d.type = "shifted";
      d.shift_mm = shift;
      d.detail = "strip " + std::to_string(s.number) + " sits " + fmt(shift, 2) + " mm " + (shift > 0 ? "ahead of" : "behind") +
                 " its place along the track (tolerance " + fmt(I.options.shift_tolerance_mm, 2) + " mm)";
    } else if (n_fwd >= 6 && fwd < 0.75) {
      // The bits read disagree with the layout's in a quarter or more of
      // the cells (a damaged glyph or two stay under that).
      // Whose glyphs are these? The strip whose layout bits they match.
      int best_strip = 0;
      double best = 0;
      for (const auto& o : I.strips.strips) {
        if (o.number == s.number) continue;
        int n = 0;
        const double a = agreement(read, layout_bits(o), n);
        if (n >= 4 && a > best) {
          best = a;
          best_strip = o.number;
        }
      }
      if (best >= 0.9 && best > fwd + 0.2) {
        const gen::Strip& o = I.strips.strips[static_cast<std::size_t>(best_strip - 1)];
        int n = 0;
        const double back = agreement(strip_bits(o), laid, n);
        d.other_strip = best_strip;
        if (n >= 4 && back >= 0.9) {
          d.type = "swapped";
          d.detail = "strips " + std::to_string(s.number) + " and " + std::to_string(best_strip) + " are swapped";
        } else {
          d.type = "foreign";
          d.detail = "strip " + std::to_string(s.number) + "'s place holds a copy of strip " + std::to_string(best_strip);
        }
      } else if (fwd < 0.6) {
        d.type = "foreign";
        d.detail = "the glyphs at strip " + std::to_string(s.number) + " belong to no strip of this layout";
      }
    }
    if (d.type.empty()) continue;
    for (std::uint64_t i = s.first; i <= s.last; ++i) claimed[I.route_first[static_cast<std::size_t>(s.route)] + (i - layout.routes[static_cast<std::size_t>(s.route)].first_index)] = 1;
    add(d);
  }
  // Runs of bad cells left over: damaged glyphs, unreadable stretches, tape missing.
  for (std::size_t r = 0; r < layout.routes.size(); ++r) {
    const auto& route = layout.routes[r];
    std::uint64_t k = 0;
    while (k < route.count) {
      const std::size_t ci = I.route_first[r] + k;
      if (claimed[ci] || !bad(I.cells[ci])) {
        ++k;
        continue;
      }
      std::uint64_t e = k;
      int counts[5] = {};
      while (e < route.count && !claimed[I.route_first[r] + e] && (bad(I.cells[I.route_first[r] + e]) || !I.cells[I.route_first[r] + e].printed)) {
        if (I.cells[I.route_first[r] + e].printed) ++counts[static_cast<int>(at(static_cast<int>(r), route.first_index + e).majority())];
        ++e;
      }
      while (e > k && !I.cells[I.route_first[r] + e - 1].printed) --e;  // trailing left-out cells are not part of it
      Defect d;
      d.route = static_cast<int>(r);
      d.index_from = route.first_index + k;
      d.index_to = route.first_index + e - 1;
      const int n = static_cast<int>(e - k);
      const int nt = counts[static_cast<int>(CellCode::no_tape)], nu = counts[static_cast<int>(CellCode::unreadable)];
      if (nt * 2 > n) {
        d.type = "missing";
        d.detail = std::to_string(n) + " cells without tape";
      } else if (n >= 3 && nu * 2 > n) {
        d.type = "unreadable";
        d.detail = std::to_string(n) + " glyphs in a row do not read";
      } else {
        d.type = "damaged";
        d.detail = std::to_string(n) + (n == 1 ? " glyph" : " glyphs") + " consistently misread or unreadable";
      }
      add(d);
      k = e;
    }
  }
  std::sort(rep.defects.begin(), rep.defects.end(), [](const Defect& a, const Defect& b) {
    return std::tie(a.route, a.index_from) < std::tie(b.route, b.index_from);
  });
  // Coverage and the map's states.
  for (std::size_t r = 0; r < layout.routes.size(); ++r) {
    const auto& route = layout.routes[r];
    RouteCoverage rc;
    rc.id = route.id;
    rc.state.assign(route.count, 0);
    std::uint64_t gap_from = 0;
    bool in_gap = false;
    for (std::uint64_t k = 0; k < route.count; ++k) {
      const Cell& c = I.cells[I.route_first[r] + k];
      const Tally& t = tally[I.route_first[r] + k];
      const bool seen = t.seen() >= 1;
      if (!c.printed) {
        rc.state[k] = 3;
      } else {
        ++rc.glyphs;
        if (seen) {
          ++rc.covered;
          rc.read_ok += t.majority() == CellCode::ok;
          rc.state[k] = 1;
        }
      }
      const bool uncovered = c.printed && !seen;
      if (uncovered && !in_gap) {
        gap_from = c.index;
        in_gap = true;
      }
      if (!uncovered && c.printed && in_gap) {
        rc.not_covered.push_back({gap_from, c.index - 1});
        in_gap = false;
      }
    }
    if (in_gap) rc.not_covered.push_back({gap_from, route.first_index + route.count - 1});
    rep.routes.push_back(rc);
  }
  for (const auto& d : rep.defects)
    for (std::uint64_t i = d.index_from; i <= d.index_to; ++i) rep.routes[static_cast<std::size_t>(d.route)].state[i - layout.routes[static_cast<std::size_t>(d.route)].first_index] = 2;
  // Thumbnails with the defect's cells outlined.
  for (const auto& d : rep.defects) {
    std::string png;
    if (d.thumbnail_frame >= 0) {
      const FrameResult& f = frames[frame_pos[d.thumbnail_frame]];
      cv::Mat img;
      cv::cvtColor(f.thumbnail, img, cv::COLOR_GRAY2BGR);
      const cv::Matx33d Hf = f.floor_from_image.inv();
      cv::Rect box;
      for (std::uint64_t i = d.index_from; i <= d.index_to; ++i) {
        const auto fc = I.floor_corners(I.cell(d.route, i), 0.6);
        std::vector<cv::Point> q;
        bool ok = true;
        for (const auto& p : fc) {
          cv::Point2d px;
          ok = ok && I.pixel_of(Hf, p, px);
          q.emplace_back(static_cast<int>(std::lround(px.x * f.thumb_scale)), static_cast<int>(std::lround(px.y * f.thumb_scale)));
        }
        if (!ok) continue;
        cv::polylines(img, q, true, cv::Scalar(40, 40, 230), 1, cv::LINE_AA);
        box = box.area() ? (box | cv::boundingRect(q)) : cv::boundingRect(q);
      }
      // The part of the frame around the defect, at most 320 x 220 px.
      if (box.area() > 0) {
        const int mx = std::max(30, box.width / 2), my = std::max(30, box.height / 2);
        box = cv::Rect(box.x - mx, box.y - my, box.width + 2 * mx, box.height + 2 * my) & cv::Rect(0, 0, img.cols, img.rows);
        if (box.area() > 0) img = img(box).clone();
      }
      const double k = std::min({1.0, 320.0 / img.cols, 220.0 / img.rows});
      if (k < 1) cv::resize(img, img, cv::Size(), k, k, cv::INTER_AREA);
      std::vector<unsigned char> buf;
      cv::imencode(".png", img, buf);
      png.assign(buf.begin(), buf.end());
    }
    rep.thumbnails_png.push_back(png);
  }
  return rep;
}

}  // namespace guidepath::verify
