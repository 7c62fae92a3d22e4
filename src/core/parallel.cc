#include "smctune/core/parallel.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace smctune {
namespace {

thread_local bool inside_parallel_for = false;

// One loop being run: the shared index counter and what the caller waits for.
struct Job {
  const std::function<void(int)>* fn = nullptr;
  int n = 0;
  std::atomic<int> next{0};
  int helpers_left = 0;         // workers still attached to this job (guarded by Pool::mutex_)
  std::exception_ptr error;     // the first exception (guarded by Pool::mutex_)
};

class Pool {
 public:
  static Pool& Instance() {
    static Pool* pool = new Pool;  // never destroyed: workers may outlive static destructors
    return *pool;
  }

  void Run(int n, int threads, const std::function<void(int)>& fn) {
    // One job at a time: a second caller (another thread's ParallelFor) waits its turn.
    std::lock_guard<std::mutex> run_lock(run_mutex_);
    auto job = std::make_shared<Job>();
    job->fn = &fn;
    job->n = n;
    const int helpers = std::min(threads, n) - 1;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      while (static_cast<int>(workers_.size()) < helpers) {
        workers_.emplace_back([this] { WorkerLoop(); });
      }
      job->helpers_left = helpers;
      job_ = job;
      wanted_ = helpers;
      ++generation_;
    }
    wake_.notify_all();
    Work(*job);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return job->helpers_left == 0; });
    job_.reset();
    if (job->error) std::rethrow_exception(job->error);
  }

 private:
  Pool() = default;

  // Takes indices until none is left; records the first exception.
  void Work(Job& job) {
    inside_parallel_for = true;
    for (int i = job.next++; i < job.n; i = job.next++) {
      try {
        (*job.fn)(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!job.error) job.error = std::current_exception();
      }
    }
    inside_parallel_for = false;
  }

  void WorkerLoop() {
    long seen = 0;
    for (;;) {
      std::shared_ptr<Job> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return generation_ != seen && wanted_ > 0; });
        seen = generation_;
        --wanted_;
        job = job_;
      }
      Work(*job);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        --job->helpers_left;
      }
      done_.notify_all();
    }
  }

  std::mutex run_mutex_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;  // detached at exit (the pool is never destroyed)
  std::shared_ptr<Job> job_;
  int wanted_ = 0;       // workers still to attach to the current job
  long generation_ = 0;  // incremented per job
};

}  // namespace

void ParallelFor(int n, int threads, const std::function<void(int)>& fn) {
  if (n <= 0) return;
  if (threads <= 1 || n == 1 || inside_parallel_for) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  Pool::Instance().Run(n, threads, fn);
}

}  // namespace smctune
