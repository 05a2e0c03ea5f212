// The executables' allocator (CMakeLists.txt, SCARA_ALLOCATOR_LIBRARIES): tcmalloc serves malloc and
// operator new in place of glibc's, and memory from it is usable and returned.
#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

#include <gtest/gtest.h>

namespace {

// The address the process's symbol lookup (the executable first, then its libraries in link order) finds.
void* Lookup(const char* name) { return dlsym(RTLD_DEFAULT, name); }

TEST(Allocator, MallocAndNewAreTcmallocs) {
  // tcmalloc exports its entry points under its own names too (tc_malloc, tc_new, ...); malloc and
  // operator new are the same functions when it is the allocator in use, glibc's when it is not.
  void* tc_malloc = Lookup("tc_malloc");
  void* tc_free = Lookup("tc_free");
  void* tc_new = Lookup("tc_new");
  ASSERT_NE(tc_malloc, nullptr) << "tcmalloc is not linked into this executable";
  ASSERT_NE(tc_free, nullptr);
  ASSERT_NE(tc_new, nullptr);
  EXPECT_EQ(Lookup("malloc"), tc_malloc);
  EXPECT_EQ(Lookup("free"), tc_free);
  EXPECT_EQ(Lookup("_Znwm"), tc_new);  // operator new(std::size_t)
  // glibc's own malloc is a different function: the lookup above is not trivially true.
  void* libc = dlopen("libc.so.6", RTLD_NOW | RTLD_NOLOAD);
  ASSERT_NE(libc, nullptr);
  EXPECT_NE(dlsym(libc, "malloc"), tc_malloc);
  dlclose(libc);
}

TEST(Allocator, AllocationsAreUsableAndReleased) {
  // Many sizes, as Ipopt's vectors come and go in every iteration; freed and reallocated blocks of one size
  // come back from the thread cache.
  for (std::size_t n = 1; n <= (std::size_t{1} << 20); n *= 3) {
    auto* p = static_cast<unsigned char*>(std::malloc(n));
    ASSERT_NE(p, nullptr);
    std::memset(p, 0xA5, n);
    EXPECT_EQ(p[n - 1], 0xA5);
    std::free(p);
  }
  auto a = std::make_unique<double[]>(1000);
  a[999] = 1.5;
  EXPECT_EQ(a[999], 1.5);
}

}  // namespace
