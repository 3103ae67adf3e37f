#pragma once
// JSON input with errors a person can act on: file, line and column for
// syntax errors, the key path (`routes[2].segments[0].arc.radius`) for
// missing or mistyped values, and a refusal of unknown `format` versions.
#include <nlohmann/json.hpp>
#include <string>

namespace guidepath {

// Parses text; a syntax error becomes InputError "FILE:LINE:COL: ...".
nlohmann::json parse_json_text(const std::string& text, const std::string& file);
nlohmann::json read_json_file(const std::string& path);

// Checks j["format"] == expected ("guidepath-layout/1"); names the file and
// what was found otherwise.
void expect_format(const nlohmann::json& j, const std::string& expected, const std::string& file);

// Typed access with the key path in the message.
double json_number(const nlohmann::json& j, const std::string& key, const std::string& where);
double json_number_or(const nlohmann::json& j, const std::string& key, double fallback, const std::string& where);
std::string json_string(const nlohmann::json& j, const std::string& key, const std::string& where);
std::string json_string_or(const nlohmann::json& j, const std::string& key, const std::string& fallback, const std::string& where);
const nlohmann::json& json_member(const nlohmann::json& j, const std::string& key, const std::string& where);

}  // namespace guidepath
