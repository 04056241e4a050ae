// Machine code for expression tapes (x86-64 Linux): each instruction of a Tape becomes a few
// SSE2 scalar instructions on its slots, so evaluating a tape costs no dispatch at all.
//
// The code is a template expansion, nothing else: every instruction is checked (its slots
// inside the tape, its operation known) before anything is emitted, and the only values a
// definition can put into the code are slot offsets and operation numbers. Layout:
//   push rbx; mov rbx, rdi            (rbx = the slots, kept across calls)
//   per instruction:
//     ADD SUB MUL DIV : movsd xmm0, [a]; op xmm0, [b]; movsd [dst], xmm0
//     SQ              : movsd xmm0, [a]; mulsd xmm0, xmm0; movsd [dst], xmm0
//     NEG ABS         : movsd xmm0, [a]; xorpd/andpd xmm0, (sign mask in xmm1); movsd [dst], xmm0
//     SQRT            : sqrtsd xmm0, [a]; movsd [dst], xmm0
//     any other       : call native_detail::eval_other(slots, op, dst, a, b)  (libm, as the interpreter)
//   pop rbx; ret
// A value still in xmm0 from the previous instruction is not loaded again (every result is
// stored all the same). The results are bit for bit the interpreter's: the same IEEE
// operations in the same order, the same library calls for everything else.
//
// Memory: one private anonymous mapping per tape, written, then made read + execute
// (never writable and executable at once); unmapped when the last copy of the tape goes.
// If the system refuses (e.g. a policy forbidding executable memory), build_native()
// returns false and the interpreter runs the tape.
#include <cstdint>
#include <cstring>
#include <new>
#include <vector>

#include "liftmpc/expression/expression.hpp"
#include "native.hpp"

#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__)
#include <sys/mman.h>
#include <unistd.h>
#define LIFTMPC_EXPR_NATIVE 1
#else
#define LIFTMPC_EXPR_NATIVE 0
#endif

namespace liftmpc::expr {

class NativeCode {
 public:
  NativeCode(void* code, std::size_t size) : code_(code), size_(size) {}
  ~NativeCode() {
#if LIFTMPC_EXPR_NATIVE
    munmap(code_, size_);
#endif
  }
  NativeCode(const NativeCode&) = delete;
  NativeCode& operator=(const NativeCode&) = delete;
  void* code() const { return code_; }

 private:
  void* code_;
  std::size_t size_;
};

#if LIFTMPC_EXPR_NATIVE

namespace {

struct Emitter {
  std::vector<std::uint8_t> b;
  void bytes(std::initializer_list<std::uint8_t> l) { b.insert(b.end(), l); }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  // F2 0F opc /r with xmm`reg` and the memory operand [rbx + 8 slot] (mod 10, rm 011).
  void sd_mem(std::uint8_t opc, int reg, std::int32_t slot) {
    bytes({0xF2, 0x0F, opc, static_cast<std::uint8_t>(0x80 | (reg << 3) | 3)});
    u32(static_cast<std::uint32_t>(slot) * 8u);
  }
  void load(std::int32_t slot) { sd_mem(0x10, 0, slot); }    // movsd xmm0, [slot]
  void store(std::int32_t slot) { sd_mem(0x11, 0, slot); }   // movsd [slot], xmm0
  void mask_op(std::uint64_t mask, std::uint8_t opc) {
    bytes({0x48, 0xB8});  // mov rax, imm64
    u64(mask);
    bytes({0x66, 0x48, 0x0F, 0x6E, 0xC8});  // movq xmm1, rax
    bytes({0x66, 0x0F, opc, 0xC1});         // xorpd / andpd xmm0, xmm1
  }
  void call_other(std::int32_t op, std::int32_t dst, std::int32_t a, std::int32_t bslot) {
    bytes({0x48, 0x89, 0xDF});  // mov rdi, rbx
    bytes({0xBE});              // mov esi, op
    u32(static_cast<std::uint32_t>(op));
    bytes({0xBA});  // mov edx, dst
    u32(static_cast<std::uint32_t>(dst));
    bytes({0xB9});  // mov ecx, a
    u32(static_cast<std::uint32_t>(a));
    bytes({0x41, 0xB8});  // mov r8d, b
    u32(static_cast<std::uint32_t>(bslot));
    bytes({0x48, 0xB8});  // mov rax, &eval_other
    u64(reinterpret_cast<std::uint64_t>(&native_detail::eval_other));
    bytes({0xFF, 0xD0});  // call rax
  }
};

bool emit(const Tape& t, Emitter& e) {
  // Slots are addressed as [rbx + 8 slot] with a 32-bit displacement.
  if (t.n_slots <= 0 || t.n_slots >= (1 << 28)) return false;
  const auto in_range = [&](std::int32_t s) { return s >= 0 && s < t.n_slots; };
  e.b.reserve(t.ins.size() * 24 + 64);
  if (__builtin_cpu_supports("avx")) e.bytes({0xC5, 0xF8, 0x77});  // vzeroupper (no SSE/AVX transition)
  e.bytes({0x53});              // push rbx (also aligns the stack for the calls)
  e.bytes({0x48, 0x89, 0xFB});  // mov rbx, rdi
  std::int32_t cached = -1;     // the slot whose value xmm0 holds, or -1
  for (const Instruction& in : t.ins) {
    if (!in_range(in.dst) || !in_range(in.a) || !in_range(in.b)) return false;
    if (static_cast<int>(in.op) > static_cast<int>(Op::SINCOS)) return false;
    switch (in.op) {
      case Op::ADD:
      case Op::SUB:
      case Op::MUL:
      case Op::DIV: {
        const std::uint8_t opc = in.op == Op::ADD ? 0x58 : in.op == Op::SUB ? 0x5C : in.op == Op::MUL ? 0x59 : 0x5E;
        const bool commutes = in.op == Op::ADD || in.op == Op::MUL;
        if (cached == in.a) {
          e.sd_mem(opc, 0, in.b);
        } else if (commutes && cached == in.b) {
          e.sd_mem(opc, 0, in.a);
        } else {
          e.load(in.a);
          e.sd_mem(opc, 0, in.b);
        }
        break;
      }
      case Op::SQ:
        if (cached != in.a) e.load(in.a);
        e.bytes({0xF2, 0x0F, 0x59, 0xC0});  // mulsd xmm0, xmm0
        break;
      case Op::NEG:
        if (cached != in.a) e.load(in.a);
        e.mask_op(0x8000000000000000ull, 0x57);
        break;
      case Op::ABS:
        if (cached != in.a) e.load(in.a);
        e.mask_op(0x7FFFFFFFFFFFFFFFull, 0x54);
        break;
      case Op::SQRT:
        e.sd_mem(0x51, 0, in.a);  // sqrtsd xmm0, [a]
        break;
      default:
        e.call_other(static_cast<std::int32_t>(in.op), in.dst, in.a, in.b);
        cached = -1;  // xmm0 is not preserved by the call
        continue;
    }
    e.store(in.dst);
    cached = in.dst;
  }
  e.bytes({0x5B, 0xC3});  // pop rbx; ret
  return true;
}

}  // namespace

bool build_native(Tape& t) {
  if (t.ins.empty()) return false;
  Emitter e;
  try {
    if (!emit(t, e)) return false;
  } catch (const std::bad_alloc&) {
    return false;
  }
  const long page = sysconf(_SC_PAGESIZE);
  const std::size_t ps = page > 0 ? static_cast<std::size_t>(page) : 4096;
  const std::size_t size = (e.b.size() + ps - 1) / ps * ps;
  void* mem = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (mem == MAP_FAILED) return false;
  std::memcpy(mem, e.b.data(), e.b.size());
  if (mprotect(mem, size, PROT_READ | PROT_EXEC) != 0) {
    munmap(mem, size);
    return false;
  }
  std::shared_ptr<const NativeCode> code;
  try {
    code = std::make_shared<const NativeCode>(mem, size);
  } catch (const std::bad_alloc&) {
    munmap(mem, size);
    return false;
  }
  t.native = std::move(code);
  t.native_entry = reinterpret_cast<void (*)(double*)>(mem);
  return true;
}

#else

bool build_native(Tape&) { return false; }

#endif

}  // namespace liftmpc::expr
