// Bare-metal runtime of the Cortex-M7 benchmark (issue 13) on QEMU's mps2-an500, or its host
// stand-in: output through ARM semihosting (SYS_WRITE0, SYS_EXIT), a reset handler that enables
// the FPU and initialises .data/.bss/constructors, a trapping _sbrk (any heap use ends the run
// with a failure), and stack painting to measure the worst stack of a component. Include in the
// one translation unit of the program (it defines the vector table and the handlers).
// Built with -DGUST_M7_HOST it is a thin layer over stdio for the host float build.
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(GUST_M7_HOST)
#include <cstdio>
#include <cstdlib>
namespace m7 {
inline void write(const char* s) { std::fputs(s, stdout); }
[[noreturn]] inline void exit_program(bool ok) { std::exit(ok ? 0 : 1); }
inline void paint_stack() {}
inline std::size_t stack_used() { return 0; }
}  // namespace m7
#else
extern "C" {
extern std::uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end;
extern std::uint32_t __stack_top, __stack_limit;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int main();
}

namespace m7 {
// ARM semihosting: bkpt 0xab with the operation in r0 and its argument in r1.
inline int semihost(int op, const void* arg) {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}
inline void write(const char* s) { semihost(0x04, s); }  // SYS_WRITE0
[[noreturn]] inline void exit_program(bool ok) {
  // SYS_EXIT with ADP_Stopped_ApplicationExit (qemu exits 0) or RunTimeErrorUnknown (exits 1).
  semihost(0x18, reinterpret_cast<const void*>(ok ? 0x20026u : 0x20023u));
  for (;;) {
  }
}

constexpr std::uint32_t kPaint = 0xC5C5C5C5u;
std::uint32_t* g_paint_top = nullptr;  // highest painted word + 1 (just below the caller's frame)

// Paints the free stack from __stack_limit to just below this function's frame.
__attribute__((noinline)) void paint_stack() {
  std::uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  g_paint_top = sp - 16;  // keep clear of this frame
  for (std::uint32_t* p = &__stack_limit; p < g_paint_top; ++p) *p = kPaint;
}
// Bytes of painted stack overwritten since paint_stack() (the deepest point reached).
__attribute__((noinline)) std::size_t stack_used() {
  std::uint32_t* p = &__stack_limit;
  while (p < g_paint_top && *p == kPaint) ++p;
  return static_cast<std::size_t>(reinterpret_cast<std::uintptr_t>(g_paint_top) - reinterpret_cast<std::uintptr_t>(p));
}
}  // namespace m7

extern "C" {
[[noreturn]] void gust_m7_reset() {
  // FPU on (CPACR: full access to CP10 and CP11) before any floating-point instruction.
  volatile std::uint32_t* cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  *cpacr |= 0xFu << 20;
  asm volatile("dsb\n\tisb" ::: "memory");
  for (std::uint32_t *s = &__data_load, *d = &__data_start; d < &__data_end;) *d++ = *s++;
  for (std::uint32_t* d = &__bss_start; d < &__bss_end;) *d++ = 0;
  for (void (**f)() = __init_array_start; f < __init_array_end; ++f) (*f)();
  m7::exit_program(main() == 0);
}
[[noreturn]] void gust_m7_fault() {
  m7::write("gust-m7: fault (hard fault, memory fault or an unexpected interrupt)\n");
  m7::exit_program(false);
}
// Vector table: initial SP, reset, then every exception to the fault handler.
__attribute__((section(".isr_vector"), used)) void (*const gust_m7_vectors[16])() = {
    reinterpret_cast<void (*)()>(&__stack_top), gust_m7_reset, gust_m7_fault, gust_m7_fault,
    gust_m7_fault, gust_m7_fault, gust_m7_fault, nullptr, nullptr, nullptr, nullptr,
    gust_m7_fault, gust_m7_fault, nullptr, gust_m7_fault, gust_m7_fault};

// No heap: newlib's malloc would grow through _sbrk; any call ends the run as a failure.
void* _sbrk(std::ptrdiff_t) {
  m7::write("gust-m7: heap use (_sbrk called)\n");
  m7::exit_program(false);
}
void __cxa_pure_virtual() { gust_m7_fault(); }
// Static objects' destructors are never run (the program ends through SYS_EXIT): registering
// them is a no-op instead of newlib's atexit list.
void* __dso_handle = nullptr;
int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }
}
// Virtual destructors reference the deleting operator delete; nothing here is heap-allocated,
// so it traps instead of pulling in free()/malloc().
void operator delete(void*) noexcept { gust_m7_fault(); }
void operator delete(void*, std::size_t) noexcept { gust_m7_fault(); }
#endif

namespace m7 {
// Numbers without printf (newlib's float formatting can allocate): integers and 9 significant
// digits in scientific notation.
inline void write_uint(unsigned long long v) {
  char b[24];
  int i = 23;
  b[i] = 0;
  do {
    b[--i] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  write(b + i);
}
inline void write_sci(double x) {
  if (x != x) return write("nan");
  if (x < 0) {
    write("-");
    x = -x;
  }
  if (x > 1.7e308) return write("inf");
  if (x == 0) return write("0.00000000e+00");
  int e = 0;
  while (x >= 10.0) x /= 10.0, ++e;
  while (x < 1.0) x *= 10.0, --e;
  unsigned long long m = static_cast<unsigned long long>(x * 1e8 + 0.5);
  if (m >= 1000000000ull) m /= 10, ++e;
  char b[32];
  int n = 0;
  b[n++] = static_cast<char>('0' + m / 100000000ull);
  b[n++] = '.';
  for (unsigned long long d = 10000000ull; d > 0; d /= 10) b[n++] = static_cast<char>('0' + (m / d) % 10);
  b[n++] = 'e';
  b[n++] = e < 0 ? '-' : '+';
  const int ae = e < 0 ? -e : e;
  if (ae >= 100) b[n++] = static_cast<char>('0' + ae / 100);
  b[n++] = static_cast<char>('0' + (ae / 10) % 10);
  b[n++] = static_cast<char>('0' + ae % 10);
  b[n] = 0;
  write(b);
}
}  // namespace m7
