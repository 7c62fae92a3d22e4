#include "smctune/core/native_library.h"

#include <dlfcn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <utility>
#include <vector>

#include "smctune/core/subprocess.h"

#ifndef SMCTUNE_CXX_COMPILER
#define SMCTUNE_CXX_COMPILER "c++"
#endif

namespace smctune {

const char* const kNativeCompileFlags[] = {"-O2", "-fPIC", "-shared", "-ffp-contract=off",
                                           "-fno-builtin", nullptr};

namespace {

namespace fs = std::filesystem;

std::string Env(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::string(v) : std::string();
}

std::string Compiler(const NativeCodeOptions& o) {
  if (!o.compiler.empty()) return o.compiler;
  const std::string env = Env("SMCTUNE_CXX");
  return env.empty() ? std::string(SMCTUNE_CXX_COMPILER) : env;
}

std::string CacheDir(const NativeCodeOptions& o) {
  if (!o.cache_dir.empty()) return o.cache_dir;
  if (const std::string env = Env("SMCTUNE_CACHE_DIR"); !env.empty()) return env;
  if (const std::string xdg = Env("XDG_CACHE_HOME"); !xdg.empty()) return xdg + "/smctune";
  if (const std::string home = Env("HOME"); !home.empty()) return home + "/.cache/smctune";
  return (fs::temp_directory_path() / ("smctune-cache-" + std::to_string(::getuid()))).string();
}

// FNV-1a, 64 bits: stable across runs and builds (std::hash need not be).
std::uint64_t Fnv1a(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string Flags() {
  std::string flags;
  for (const char* const* f = kNativeCompileFlags; *f != nullptr; ++f) flags += std::string(" ") + *f;
  return flags;
}

void* Open(const std::string& path, std::string* error) {
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = ::dlerror();
    *error = "cannot load " + path + ": " + (why != nullptr ? why : "unknown error");
  }
  return handle;
}

}  // namespace

std::shared_ptr<const NativeLibrary> NativeLibrary::Load(const std::string& source,
                                                         const NativeCodeOptions& options,
                                                         std::string* error) {
  const std::string compiler = Compiler(options);
  char hash[17];
  std::snprintf(hash, sizeof(hash), "%016llx",
                static_cast<unsigned long long>(
                    Fnv1a(compiler + "\n" + Flags() + "\n" + source)));
  const fs::path dir = CacheDir(options);
  const fs::path path = dir / ("smctune-" + std::string(hash) + ".so");
  std::error_code ec;
  if (fs::exists(path, ec)) {
    if (void* handle = Open(path.string(), error)) {
      return std::shared_ptr<const NativeLibrary>(new NativeLibrary(handle, path.string(), false));
    }
  }
  fs::create_directories(dir, ec);
  if (ec) {
    *error = "cannot create the cache folder " + dir.string() + ": " + ec.message();
    return nullptr;
  }
  // Temporaries beside the target, unique per process and call: renamed into place when complete.
  static std::atomic<int> calls{0};
  const std::string stem = "." + std::string(hash) + ".tmp." + std::to_string(::getpid()) + "." +
                           std::to_string(calls.fetch_add(1));
  const fs::path cc = dir / (stem + ".cc"), so = dir / (stem + ".so");
  {
    std::ofstream out(cc);
    out << source;
    if (!out.flush()) {
      *error = "cannot write " + cc.string();
      return nullptr;
    }
  }
  std::vector<std::string> args = {compiler};
  for (const char* const* f = kNativeCompileFlags; *f != nullptr; ++f) args.push_back(*f);
  args.insert(args.end(), {"-o", so.string(), cc.string()});
  std::string output;
  const int status = RunProcess("", args, &output);
  fs::remove(cc, ec);
  if (status != 0) {
    fs::remove(so, ec);
    *error = status == -1 || (WIFEXITED(status) && WEXITSTATUS(status) == 127)
                 ? "cannot run the C++ compiler '" + compiler + "' (set SMCTUNE_CXX)"
                 : "the C++ compiler '" + compiler + "' failed: " + output.substr(0, 2000);
    return nullptr;
  }
  fs::rename(so, path, ec);
  if (ec) {
    fs::remove(so, ec);
    *error = "cannot move the compiled library into " + path.string() + ": " + ec.message();
    return nullptr;
  }
  void* handle = Open(path.string(), error);
  if (handle == nullptr) return nullptr;
  return std::shared_ptr<const NativeLibrary>(new NativeLibrary(handle, path.string(), true));
}

NativeLibrary::~NativeLibrary() { ::dlclose(handle_); }

void* NativeLibrary::Symbol(const std::string& name) const {
  return ::dlsym(handle_, name.c_str());
}

}  // namespace smctune
