#pragma once
// Options of the thesis' pipeline (thesis.h), part of DecodeOptions.
#include <string>

namespace guidepath::decode::thesis {

struct ThesisOptions {
  int min_contour_px = 40;              // boundary pixels per glyph contour (the thesis: 50-250 at 512x512)
  int max_contour_px = 4000;
  double scan_along_adplu = 0.5;        // scan-along: new vertex once |area deviation| / length exceeds this (px)
  double max_point_error_px = 1;        // split-and-merge: eps_max; E_max = eps_max / 4 (eq III.22)
  int max_adjust_passes = 20;           // vertex adjustment by descent: passes around the contour at most
  double colang_deg = 45;               // trusion parser: two LINEs at most this far apart are collinear
  double break_px = 3.5;                // trusion parser: segments at most this long are BREAKs ...
  double break_modules = 0.7;           // ... and at most this many of the glyph's modules
  int max_breaks = 3;                   // a BREAK is at most this many short segments (the thesis' buffer of four: 2)
  double h_ratio = 0.65;                // tree search: second / first longest (per direction) above this -> H
  double ratio_tolerance = 0.2;         // tree search: sorted length ratios within this of the model's
  double hash_tolerance_modules = 0.4;  // geometric hashing: a scene vertex within this of a model vertex matches
  int min_matched_vertices = 10;        // of the model's 12
  std::string pose = "auto";            // per-glyph 3D: auto | flat-earth | least-squares | image
  int pose_iterations = 200;            // Algorithm IV.1 at most (the thesis: 3-5; small glyphs need far more)
  double neighbour_tolerance = 0.3;     // Algorithm V.1: |d - d0| <= this d0 is a first-order neighbour
  int max_neighbour_order = 3;          // a second-order neighbour is at most this many pitches away
  void check() const;
};

}  // namespace guidepath::decode::thesis
