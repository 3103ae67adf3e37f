#include "common/json_file.h"

#include <cmath>

#include "common/atomic_file.h"
#include "common/error.h"

namespace guidepath {

nlohmann::json parse_json_text(const std::string& text, const std::string& file) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based: the character at which parsing failed.
    std::string what = e.what();
    const auto pos = what.find("syntax error");
    if (pos != std::string::npos) what = what.substr(pos);
    const auto nl = what.find('\n');
    if (nl != std::string::npos) what = what.substr(0, nl);
    throw InputError(text_place(text, e.byte == 0 ? 0 : e.byte - 1, file) + ": invalid JSON: " + what);
  } catch (const nlohmann::json::exception& e) {
    // The parser's other error is a number too large for a double
    // (out_of_range 406, "number overflow parsing '1e400'"): it carries no
    // position, so the number is looked up in the text.
    const std::string what = e.what();
    const auto q0 = what.find('\''), q1 = q0 == std::string::npos ? q0 : what.find('\'', q0 + 1);
    if (q1 != std::string::npos) {
      const std::string number = what.substr(q0 + 1, q1 - q0 - 1);
      const auto at = text.find(number);
      throw InputError(text_place(text, at == std::string::npos ? 0 : at, file) + ": invalid JSON: the number " + number +
                       " is too large for a double; write a finite number");
    }
    throw InputError(file + ": invalid JSON: " + what);
  }
}

nlohmann::json read_json_file(const std::string& path) { return parse_json_text(read_text_file(path), path); }

void expect_format(const nlohmann::json& j, const std::string& expected, const std::string& file) {
  if (!j.is_object()) throw_input_error(file, "expected a JSON object with \"format\": \"" + expected + "\"");
  if (!j.contains("format")) throw_input_error(file, "no \"format\" key; expected \"" + expected + "\"");
  if (!j["format"].is_string() || j["format"].get<std::string>() != expected)
    throw_input_error(file, "format " + j["format"].dump() + " is not one this version reads; expected \"" + expected + "\"");
}

const nlohmann::json& json_member(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object()) throw_input_error(where, "expected an object");
  if (!j.contains(key)) throw_input_error(where + "." + key, "missing");
  return j[key];
}

double json_number(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const nlohmann::json& v = json_member(j, key, where);
  if (!v.is_number()) throw_input_error(where + "." + key, "expected a number, got " + v.dump());
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw_input_error(where + "." + key, "not a finite number");
  return d;
}

double json_number_or(const nlohmann::json& j, const std::string& key, double fallback, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) return fallback;
  return json_number(j, key, where);
}

std::string json_string(const nlohmann::json& j, const std::string& key, const std::string& where) {
  const nlohmann::json& v = json_member(j, key, where);
  if (!v.is_string()) throw_input_error(where + "." + key, "expected a string, got " + v.dump());
  return v.get<std::string>();
}

std::string json_string_or(const nlohmann::json& j, const std::string& key, const std::string& fallback, const std::string& where) {
  return j.is_object() && j.contains(key) ? json_string(j, key, where) : fallback;
}

}  // namespace guidepath
