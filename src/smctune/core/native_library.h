#pragma once
// Generated C++ compiled on request into a shared object and loaded (dlopen): the only unit that
// invokes the C++ compiler or the dynamic loader. Used for plant files with plant.code = native.
//
// A library is cached by a hash of its source, the compiler and the flags: the first use of a
// source compiles it (about a second), every later one, in any process, loads the cached file.
// The object is compiled into a temporary file and renamed into the cache, so concurrent runs
// and killed ones never leave or load a half-written library.

#include <memory>
#include <string>

namespace smctune {

struct NativeCodeOptions {
  // The C++ compiler. Empty: $SMCTUNE_CXX, else the compiler smctune was built with.
  std::string compiler;
  // Where compiled libraries are kept. Empty: $SMCTUNE_CACHE_DIR, else $XDG_CACHE_HOME/smctune,
  // else $HOME/.cache/smctune.
  std::string cache_dir;
};

// The flags every library is compiled with: optimised, position-independent, no floating-point
// contraction or reassociation, and no built-in math (a call to sin or pow stays a call to the C
// library, never folded or rewritten), so that generated code rounds exactly as written.
extern const char* const kNativeCompileFlags[];  // null-terminated

class NativeLibrary {
 public:
  // Compiles (or finds in the cache) and loads `source`. Returns null with *error (the
  // compiler's or the loader's message) if it cannot.
  static std::shared_ptr<const NativeLibrary> Load(const std::string& source,
                                                   const NativeCodeOptions& options,
                                                   std::string* error);
  ~NativeLibrary();
  NativeLibrary(const NativeLibrary&) = delete;
  NativeLibrary& operator=(const NativeLibrary&) = delete;

  // The address of an extern "C" symbol; null if absent.
  void* Symbol(const std::string& name) const;
  // The cached shared object it was loaded from.
  const std::string& path() const { return path_; }
  // Whether Load compiled it (false: found in the cache).
  bool compiled() const { return compiled_; }

 private:
  NativeLibrary(void* handle, std::string path, bool compiled)
      : handle_(handle), path_(std::move(path)), compiled_(compiled) {}
  void* handle_;
  std::string path_;
  bool compiled_;
};

}  // namespace smctune
