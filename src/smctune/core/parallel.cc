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

// One loop being run: the shared index counter and what its caller waits for.
struct Job {
  const std::function<void(int)>* fn = nullptr;
  int n = 0;
  std::atomic<int> next{0};
  int wanted = 0;            // helpers that may still attach (guarded by Pool::mutex_)
  int attached = 0;          // helpers working on it now (guarded by Pool::mutex_)
  std::exception_ptr error;  // the first exception (guarded by Pool::mutex_)
};

// Loops of several callers (e.g. tunings of several configs on their own threads) run at once:
// each caller works on its own loop, and a free worker joins the oldest loop that still has
// indices and wants helpers, so that no core idles while any loop has work.
class Pool {
 public:
  static Pool& Instance() {
    static Pool* pool = new Pool;  // never destroyed: workers may outlive static destructors
    return *pool;
  }

  void Run(int n, int threads, const std::function<void(int)>& fn) {
    auto job = std::make_shared<Job>();
    job->fn = &fn;
    job->n = n;
    const int helpers = std::min(threads, n) - 1;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      while (static_cast<int>(workers_.size()) < helpers) {
        workers_.emplace_back([this] { WorkerLoop(); });
      }
      job->wanted = helpers;
      jobs_.push_back(job);
    }
    wake_.notify_all();
    Work(*job);
    std::unique_lock<std::mutex> lock(mutex_);
    job->wanted = 0;  // every index is taken: no helper joins any more
    jobs_.erase(std::find(jobs_.begin(), jobs_.end(), job));
    done_.wait(lock, [&] { return job->attached == 0; });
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

  // The oldest loop a worker may join (null: none). Called with mutex_ held.
  std::shared_ptr<Job> Joinable() const {
    for (const auto& job : jobs_) {
      if (job->wanted > 0 && job->next.load() < job->n) return job;
    }
    return nullptr;
  }

  void WorkerLoop() {
    for (;;) {
      std::shared_ptr<Job> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return (job = Joinable()) != nullptr; });
        --job->wanted;
        ++job->attached;
      }
      Work(*job);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        --job->attached;
      }
      done_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;          // detached at exit (the pool is never destroyed)
  std::vector<std::shared_ptr<Job>> jobs_;    // loops in progress, oldest first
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
