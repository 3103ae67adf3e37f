#pragma once
// Output files that are never half-written: contents go to a temporary name
// in the same folder and are renamed into place on commit(). A batch commits
// several files only after every one of them was produced.
#include <filesystem>
#include <string>
#include <vector>

namespace guidepath {

// Writes `contents` to `path` atomically. Throws InputError naming the path
// when the folder cannot be written.
void write_file_atomic(const std::filesystem::path& path, const std::string& contents);

// Collects files in memory (or on temporary names) and renames them all into
// place on commit(); on destruction without commit, removes the temporaries.
class FileBatch {
 public:
  explicit FileBatch(std::filesystem::path dir);
  ~FileBatch();
  FileBatch(const FileBatch&) = delete;
  FileBatch& operator=(const FileBatch&) = delete;
  // Writes contents to a temporary file now, to be renamed to `name` on commit.
  void add(const std::string& name, const std::string& contents);
  // A temporary path for a producer that writes the file itself (cairo).
  std::filesystem::path temp_path(const std::string& name);
  void commit();
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> pending_;  // temp, final
  bool committed_ = false;
};

// Creates `dir` (and parents); throws InputError naming it on failure.
void ensure_directory(const std::filesystem::path& dir, const std::string& flag);

// Reads a whole text file; throws InputError naming it when unreadable.
std::string read_text_file(const std::filesystem::path& path);

}  // namespace guidepath
