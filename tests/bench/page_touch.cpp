// First touch of fresh memory: 4 KiB pages against transparent huge pages (grids/huge_pages.h).
// Not run by CI. Run: build/bin/cagebake_bench_page_touch [MiB]
// Prints, per mode, the seconds of the first touch of MiB of a fresh anonymous mapping and of a
// second pass (the baseline: the same bytes once mapped).
#include <sys/mman.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

int main(int argc, char** argv) {
  const std::size_t mib = argc > 1 ? std::size_t(std::atoi(argv[1])) : 64, n = mib << 20;
  const std::size_t huge = std::size_t(2) << 20;
  const char* names[3] = {"4 KiB pages, one write per page", "huge pages, one write per page", "huge pages, memset"};
  std::printf("%-34s %12s %12s\n", "mode", "first touch", "second pass");
  for (int mode = 0; mode < 3; ++mode) {
    char* base = static_cast<char*>(::mmap(nullptr, n + huge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0));
    if (base == MAP_FAILED) return 1;
    char* a = reinterpret_cast<char*>((reinterpret_cast<std::uintptr_t>(base) + huge - 1) & ~(huge - 1));
    if (mode > 0) ::madvise(a, n, MADV_HUGEPAGE);
    auto t = std::chrono::steady_clock::now();
    if (mode == 2) std::memset(a, 0, n);
    else
      for (std::size_t i = 0; i < n; i += 4096) a[i] = 1;
    const double first = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    t = std::chrono::steady_clock::now();
    std::memset(a, 1, n);
    const double second = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    std::printf("%-34s %10.4f s %10.4f s\n", names[mode], first, second);
    ::munmap(base, n + huge);
  }
  return 0;
}
