// `guidepath sequence`: primitive polynomials, m-sequences and window
// conversions (SPEC §1, §4).
#include <cstdint>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "app/commands.h"
#include "common/error.h"
#include "common/factor.h"
#include "common/msequence.h"
#include "common/primitive.h"
#include "common/window_index.h"
#include "common/window_text.h"
#include "common/window_profile.h"

namespace guidepath::app {

namespace {

struct SequenceFlags {
  int order = 0;
  std::string poly;
  bool list = false;
  bool count = false;
  std::uint64_t limit = 0;
  bool bits = false;
  std::uint64_t start = 0;
  std::optional<std::uint64_t> length;
  std::optional<std::string> window_at;
  std::optional<std::string> index_of;
  std::string method = "dlog";
  std::uint64_t milestone_every = 64;
  std::optional<std::string> check;
  std::vector<int> profile;
  int best_for = 0;
  bool json = false;
};

nlohmann::json taps_json(gf2::Poly p) { return gf2::taps(p); }

std::uint64_t parse_index(const std::string& text, const std::string& where) {
  if (text.empty() || text.size() > 20 || text.find_first_not_of("0123456789") != std::string::npos)
    throw_input_error(where, "'" + text + "' is not a non-negative integer index");
  try {
    return std::stoull(text);
  } catch (const std::exception&) {
    throw_input_error(where, "'" + text + "' is too large for an index");
  }
}

gf2::Poly resolve_poly(const SequenceFlags& f) {
  if (f.order != 0) check_order(f.order, "--order");
  if (!f.poly.empty()) {
    const gf2::Poly p = gf2::parse_poly(f.poly, "--poly");
    const int d = gf2::degree(p);
    if (f.order != 0 && d != f.order)
      throw_input_error("--poly", gf2::to_hex(p) + " has degree " + std::to_string(d) + " but --order is " +
                                      std::to_string(f.order) + "; drop one of them or make them agree");
    if (d < kMinOrder || d > kMaxOrder)
      throw_input_error("--poly", gf2::to_hex(p) + " has degree " + std::to_string(d) + "; orders " +
                                      std::to_string(kMinOrder) + " to " + std::to_string(kMaxOrder) + " are supported");
    return p;
  }
  if (f.order == 0) throw_input_error("", "give --order N or --poly MASK (see --help)");
  return default_polynomial(f.order);
}

int run_check(const SequenceFlags& f) {
  // SPEC §4 writes `--order N [--poly MASK] --check`: without its own
  // value the check is of the polynomial the other flags give.
  const gf2::Poly p = f.check->empty() ? resolve_poly(f) : gf2::parse_poly(*f.check, "--check");
  const PrimitivityReport r = check_primitive(p);
  if (f.json) {
    nlohmann::json j = {{"polynomial", gf2::to_hex(p)}, {"algebraic", gf2::to_algebraic(p)},
                        {"taps", taps_json(p)}, {"degree", r.degree}, {"primitive", r.primitive},
                        {"irreducible", r.irreducible}, {"reason", r.reason}};
    if (r.factor != 0) j["factor"] = gf2::to_hex(r.factor);
    if (r.order_of_x != 0) j["order_of_x"] = r.order_of_x;
    if (r.group_order != 0) j["group_order"] = r.group_order;
    std::cout << j.dump() << "\n";
  } else {
    std::cout << r.reason << "\n";
  }
  return r.primitive ? 0 : 1;
}

int run_enumerate(const SequenceFlags& f) {
  if (f.order == 0) throw_input_error("--order", "--list and --count need --order N");
  check_order(f.order, "--order");
  if (f.count) {
    const std::uint64_t c = count_primitive(f.order);
    const std::uint64_t expected = expected_primitive_count(f.order);
    if (f.json)
      std::cout << nlohmann::json{{"order", f.order}, {"count", c}, {"expected", expected}}.dump() << "\n";
    else
      std::cout << c << "\n";
    return c == expected ? 0 : 1;
  }
  std::uint64_t listed = 0;
  for_each_primitive(f.order, [&](gf2::Poly p) {
    if (f.json)
      std::cout << nlohmann::json{{"polynomial", gf2::to_hex(p)}, {"taps", taps_json(p)}}.dump() << "\n";
    else
      std::cout << gf2::to_hex(p) << "  " << gf2::to_algebraic(p) << "\n";
    ++listed;
    return f.limit == 0 || listed < f.limit;
  });
  return 0;
}

nlohmann::json describe(const MSequence& seq) {
  const gf2::Poly p = seq.polynomial();
  std::string fill(static_cast<std::size_t>(seq.order() - 1), '0');
  fill += '1';
  return {{"order", seq.order()},
          {"polynomial", gf2::to_hex(p)},
          {"algebraic", gf2::to_algebraic(p)},
          {"taps", taps_json(p)},
          {"fill", fill},
          {"period", seq.period()}};
}

int run_best_for(const SequenceFlags& f) {
  if (f.order == 0) throw_input_error("--best-for", "needs --order N");
  check_order(f.order, "--order");
  const gf2::Poly p = best_profile_polynomial(f.order, f.best_for);
  const gf2::Poly d = default_polynomial(f.order);
  const std::vector<int> ks = {f.best_for, f.best_for + 2, f.best_for + 4, f.best_for + 6};
  const auto dp = window_distances(MSequence(p), ks), dd = window_distances(MSequence(d), ks);
  if (f.json) {
    std::cout << nlohmann::json{{"order", f.order}, {"k", ks}, {"best", gf2::to_hex(p)}, {"best_d", dp}, {"default", gf2::to_hex(d)}, {"default_d", dd}}.dump() << "\n";
    return 0;
  }
  std::cout << gf2::to_hex(p) << "  " << gf2::to_algebraic(p) << "\n";
  std::cout << "k        ";
  for (int k : ks) std::cout << " " << k;
  std::cout << "\nd(k)     ";
  for (int v : dp) std::cout << " " << v;
  std::cout << "   (default " << gf2::to_hex(d) << ":";
  for (int v : dd) std::cout << " " << v;
  std::cout << ")\n";
  return 0;
}

int run_sequence(const SequenceFlags& f) {
  if (f.check) return run_check(f);
  if (f.best_for) return run_best_for(f);
  if (f.list || f.count) return run_enumerate(f);
  const gf2::Poly p = resolve_poly(f);
  const MSequence seq(p, f.poly.empty() ? "--order" : "--poly");
  const int n = seq.order();

  if (f.window_at) {
    const std::uint64_t i = parse_index(*f.window_at, "--window-at");
    if (i >= seq.period())
      throw_input_error("--window-at", "index " + std::to_string(i) + " is beyond the period " +
                                           std::to_string(seq.period()) + "; use 0.." + std::to_string(seq.period() - 1));
    const Window w = seq.window_at(i);
    if (f.json) {
      nlohmann::json j = describe(seq);
      j["index"] = i;
      j["window"] = seq.window_string(w);
      j["window_hex"] = window_hex(w, n);
      std::cout << j.dump() << "\n";
    } else {
      std::cout << seq.window_string(w) << "\n";
    }
    return 0;
  }
  if (f.index_of) {
    const Window w = parse_window(*f.index_of, n, "--index-of");
    IndexerOptions options;
    options.milestone_period = f.milestone_every;
    options.check();
    const IndexMethod method = parse_index_method(f.method, "--method");
    const auto indexer = make_indexer(seq, method, options);
    const std::uint64_t i = indexer->index_of(w);
    if (f.json) {
      nlohmann::json j = describe(seq);
      j["window"] = seq.window_string(w);
      j["window_hex"] = window_hex(w, n);
      j["index"] = i;
      j["method"] = std::string(to_string(method));
      std::cout << j.dump() << "\n";
    } else {
      std::cout << i << "\n";
    }
    return 0;
  }
  if (!f.profile.empty()) {
    if (n > kMaxProfileOrder) throw_input_error("--profile", "profiles scan one period: orders up to " + std::to_string(kMaxProfileOrder));
    for (int k : f.profile)
      if (k < n || k > 4096) throw_input_error("--profile", "k = " + std::to_string(k) + " must be between the order and 4096");
    const auto d = window_distances(seq, f.profile);
    if (f.json) {
      nlohmann::json j = describe(seq);
      j["k"] = f.profile;
      j["d"] = d;
      std::cout << j.dump() << "\n";
    } else {
      for (std::size_t i = 0; i < d.size(); ++i) std::cout << "d(" << f.profile[i] << ") = " << d[i] << "\n";
    }
    return 0;
  }
  if (f.bits) {
    if (f.start >= seq.period())
      throw_input_error("--start", "index " + std::to_string(f.start) + " is beyond the period " + std::to_string(seq.period()));
    const std::uint64_t length = f.length.value_or(seq.period());
    if (length > (std::uint64_t{1} << 32))
      throw_input_error("--length", "at most 2^32 bits are printed at once; give a smaller --length");
    // Print in chunks so that a long sequence streams.
    const std::uint64_t chunk = std::uint64_t{1} << 20;
    if (f.json) std::cout << "{\"order\":" << n << ",\"polynomial\":\"" << gf2::to_hex(p) << "\",\"start\":" << f.start << ",\"bits\":\"";
    for (std::uint64_t done = 0; done < length; done += chunk) {
      const std::uint64_t now = std::min(chunk, length - done);
      std::cout << seq.bits((f.start + done) % seq.period(), now);
    }
    std::cout << (f.json ? "\"}\n" : "\n");
    return 0;
  }
  // No action: describe the sequence.
  const nlohmann::json d = describe(seq);
  if (f.json) {
    std::cout << d.dump() << "\n";
    return 0;
  }
  std::cout << "order        " << n << "\n"
            << "polynomial   " << gf2::to_hex(p) << " = " << gf2::to_algebraic(p) << "  taps " << d["taps"].dump() << "\n"
            << "period       2^" << n << " - 1 = " << seq.period() << "\n"
            << "fill         a(0..n-2) = 0, a(n-1) = 1: window 0 is " << d["fill"].get<std::string>() << "\n";
  std::string fwd = "a(i+" + std::to_string(n) + ") =";
  std::string rev = "a(i) = a(i+" + std::to_string(n) + ")";
  bool first = true;
  for (int k = n - 1; k >= 0; --k) {
    if (!((p >> k) & 1u)) continue;
    fwd += (first ? " a(i+" : " + a(i+") + std::to_string(k) + ")";
    first = false;
    if (k >= 1) rev += " + a(i+" + std::to_string(k) + ")";
  }
  std::cout << "forward      " << fwd << "\n"
            << "reverse      " << rev << "\n";
  return 0;
}

}  // namespace

Command add_sequence_command(CLI::App& parent) {
  auto flags = std::make_shared<SequenceFlags>();
  CLI::App* sub = parent.add_subcommand("sequence", "Primitive polynomials, m-sequences and window <-> index conversion");
  sub->add_option("--order", flags->order, "Sequence order n (2..63; tapes use 3..32)");
  sub->add_option("--poly", flags->poly, "Feedback polynomial: hex mask 0x1053, taps [12,6,4,1,0] or x^12+x^6+x^4+x+1 (default: SPEC §1 default for --order)");
  sub->add_flag("--list", flags->list, "List every primitive polynomial of --order, in increasing mask order (streams)");
  sub->add_option("--limit", flags->limit, "With --list: stop after this many");
  sub->add_flag("--count", flags->count, "Count the primitive polynomials of --order by enumeration (exit 1 if it differs from phi(2^n-1)/n)");
  sub->add_flag("--bits", flags->bits, "Print the sequence a(start) ... as 0/1 (one period unless --length)");
  sub->add_option("--start", flags->start, "With --bits: first index (default 0)");
  sub->add_option("--length", flags->length, "With --bits: number of bits");
  sub->add_option("--window-at", flags->window_at, "Print the window W(I) = a(I) ... a(I+n-1), by jump-ahead")->type_name("I");
  sub->add_option("--index-of", flags->index_of, "Print the index of an n-bit window given as 0/1 or E/H, a(i) first")->type_name("BITS");
  sub->add_option("--method", flags->method, "With --index-of: table, milestone, serial or dlog (default dlog)");
  sub->add_option("--milestone-every", flags->milestone_every, "With --method milestone: milestone period t (default 64)");
  sub->add_option("--check", flags->check,
                  "Say whether POLY (without one: --poly, or --order's default) is primitive, and if not why: a factor, or the order of x (exit 1 if not)")
      ->expected(0, 1)
      ->type_name("[POLY]");
  sub->add_option("--profile", flags->profile, "Window distance d(k) for these k: the least Hamming distance between two positions' k-glyph windows")->delimiter(',')->type_name("K,K,...");
  sub->add_option("--best-for", flags->best_for, "With --order (<= 16): the primitive polynomial with the best d(k), d(k+2), ... for k glyphs in view")->type_name("K");
  sub->add_flag("--json", flags->json, "Machine-readable output (JSON; JSON Lines for --list)");
  sub->footer(
      "Examples:\n"
      "  guidepath sequence --order 12                      describe the default sequence of order 12\n"
      "  guidepath sequence --order 8 --count               number of primitive polynomials of degree 8 (16)\n"
      "  guidepath sequence --order 5 --list                0x25  x^5+x^2+1, ...\n"
      "  guidepath sequence --order 4 --bits                000100110101111\n"
      "  guidepath sequence --order 12 --window-at 1000     the 12 bits at index 1000\n"
      "  guidepath sequence --order 12 --index-of 000000000001   -> 0\n"
      "  guidepath sequence --order 8 --index-of HHHHHHHE --method milestone --milestone-every 16\n"
      "  guidepath sequence --check 0x12                    x^4+x is reducible: ...\n"
      "  guidepath sequence --order 4 --poly 0x19 --check   x^4+x^3+1 is primitive ...\n"
      "  guidepath sequence --poly [16,5,3,2,0] --json\n"
      "  guidepath sequence --order 12 --profile 12,16,20,24       d(k): 1 1 3 4\n"
      "  guidepath sequence --order 12 --best-for 16                a polynomial with d(16) = 2");
  return {sub, [flags] { return run_sequence(*flags); }};
}

}  // namespace guidepath::app
