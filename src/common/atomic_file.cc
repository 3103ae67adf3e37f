#include "common/atomic_file.h"

#include <fstream>
#include <random>
#include <sstream>
#include <system_error>
#include <unistd.h>

#include "common/error.h"

namespace guidepath {

namespace fs = std::filesystem;

namespace {

fs::path temp_name_for(const fs::path& final_path) {
  static std::mt19937_64 rng(std::random_device{}());
  std::ostringstream name;
  // The extension stays last: writers such as OpenCV's pick the format from it.
  name << "." << final_path.stem().string() << ".tmp-" << ::getpid() << "-" << std::hex << (rng() & 0xffffff)
       << final_path.extension().string();
  return final_path.parent_path() / name.str();
}

void write_raw(const fs::path& path, const std::string& contents, const fs::path& shown) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw_input_error(shown.string(), "cannot write here; check the folder exists and is writable");
  out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  out.close();
  if (!out) throw_input_error(shown.string(), "writing failed (disk full?)");
}

}  // namespace

void write_file_atomic(const fs::path& path, const std::string& contents) {
  const fs::path tmp = temp_name_for(path);
  try {
    write_raw(tmp, contents, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw_input_error(path.string(), "cannot replace the file: " + ec.message());
  }
}

FileBatch::FileBatch(fs::path dir) : dir_(std::move(dir)) {}

FileBatch::~FileBatch() {
  if (committed_) return;
  std::error_code ec;
  for (const auto& [tmp, fin] : pending_) fs::remove(tmp, ec);
}

void FileBatch::add(const std::string& name, const std::string& contents) {
  const fs::path fin = dir_ / name;
  const fs::path tmp = temp_name_for(fin);
  pending_.emplace_back(tmp, fin);
  write_raw(tmp, contents, fin);
}

fs::path FileBatch::temp_path(const std::string& name) {
  const fs::path fin = dir_ / name;
  const fs::path tmp = temp_name_for(fin);
  pending_.emplace_back(tmp, fin);
  return tmp;
}

void FileBatch::commit() {
  for (const auto& [tmp, fin] : pending_) {
    std::error_code ec;
    fs::rename(tmp, fin, ec);
    if (ec) throw_input_error(fin.string(), "cannot move the finished file into place: " + ec.message());
  }
  committed_ = true;
}

void ensure_directory(const fs::path& dir, const std::string& flag) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw_input_error(flag, "'" + dir.string() + "' exists and is not a folder; give a folder");
    return;
  }
  fs::create_directories(dir, ec);
  if (ec) throw_input_error(flag, "cannot create folder '" + dir.string() + "': " + ec.message());
}

std::string read_text_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw_input_error(path.string(), "no such file; check the path");
  if (fs::is_directory(path, ec)) throw_input_error(path.string(), "is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_input_error(path.string(), "cannot be read; check its permissions");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace guidepath
