#include "tests/test_util.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "smctune/core/config_error.h"
#include "smctune/objective/metrics.h"

namespace smctune::test {

std::string FreshOutputDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(SMCTUNE_TEST_OUTPUT_DIR) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir.parent_path());
  return dir.string();
}

std::string ConfigPath(const std::string& file) {
  return std::string(SMCTUNE_SOURCE_DIR) + "/configs/" + file;
}

std::vector<std::string> ShippedPlantFiles() {
  std::vector<std::string> files;
  const std::string suffix = ".plant.ini";
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(SMCTUNE_SOURCE_DIR) + "/problems")) {
    const std::string name = entry.path().filename().string();
    if (name.size() > suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      files.push_back(name);
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int SpawnSmctune(const std::vector<std::string>& args, const std::string& log,
                 double write_pause_s, const std::string& cwd) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(126);
    if (write_pause_s > 0) {
      setenv("SMCTUNE_TEST_WRITE_PAUSE_S", std::to_string(write_pause_s).c_str(), 1);
    }
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    std::vector<char*> argv = {const_cast<char*>(SMCTUNE_BINARY)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int WaitExit(int pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

RunConfig PaperRun(const std::string& plant, const std::string& controller,
                   const std::string& scenario, std::vector<std::string> overrides) {
  return LoadNamedRun(plant, controller, scenario, std::move(overrides));
}

SimulationResult SimulateRun(const RunConfig& run) { return smctune::SimulateRun(run); }

double ErrorRmse(const RunConfig& run, const SimulationResult& result, const std::string& signal,
                 double start_s, double end_s) {
  const int column = ErrorColumn(*run.plants.truth, signal);
  if (column < 0) throw ConfigError("no error signal " + signal);
  return Rmse(result.trajectory.time, result.trajectory.errors.col(column), {start_s, end_s});
}

std::string WriteDoubleIntegratorPlant(const std::string& tag, const DoubleIntegratorSpec& spec) {
  const std::string dir = FreshOutputDir(tag + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/double_integrator.plant.ini";
  std::ofstream out(path);
  out.precision(17);
  out << "[plant]\nname = double_integrator\nsummary = y'' = u (test plant)\norder = 2\n"
      << "[states]\nnames = y v\nunits = m m/s\nscales = 1 1\nlower = -100 -100\n"
      << "upper = 100 100\n"
      << "[inputs]\nnames = u\nunits = N\nlower = " << -spec.input_limit
      << "\nupper = " << spec.input_limit << "\n"
      << "[outputs]\nnames = y\nunits = m\n"
      << "[dynamics]\ny = v\nv = " << spec.input_gain << "*u\n"
      << "[chain]\ny.0 = y\ny.1 = v\n"
      << "[control]\nf.y = 0\nb.y.u = " << spec.input_gain << "\n"
      << "[scenario.run]\nhorizon_s = " << spec.horizon_s << " s positive\n"
      << "[reference]\ny.0 = " << spec.reference[0] << "\ny.1 = " << spec.reference[1]
      << "\ny.2 = " << spec.reference[2] << "\n"
      << "[initial]\ny = " << spec.y0 << "\nv = " << spec.v0 << "\n";
  return path;
}

}  // namespace smctune::test

namespace smctune::test {

double SlidingRateAlongFlow(const Controller& law, const Gains& gains, const std::vector<double>& e,
                            const std::vector<double>& z, double yd_n, double h) {
  const int n = law.order();
  std::vector<double> zdot(z.size() + 1);
  const LawOutput here = law.CalcLaw(e.data(), yd_n, z.data(), gains.data(), zdot.data());
  std::vector<double> flow(e.size());
  for (int k = 0; k + 1 < n; ++k) flow[static_cast<std::size_t>(k)] = e[static_cast<std::size_t>(k + 1)];
  flow[static_cast<std::size_t>(n - 1)] = here.nu - yd_n;
  auto sliding_at = [&](double step) {
    std::vector<double> es(e), zs(z), scratch(z.size() + 1);
    for (std::size_t k = 0; k < e.size(); ++k) es[k] += step * flow[k];
    for (std::size_t m = 0; m < z.size(); ++m) zs[m] += step * zdot[m];
    return law.CalcLaw(es.data(), yd_n, zs.data(), gains.data(), scratch.data()).sliding;
  };
  return (sliding_at(h) - sliding_at(-h)) / (2 * h);
}

}  // namespace smctune::test
