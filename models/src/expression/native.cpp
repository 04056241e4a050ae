// Machine code for expression tapes (x86-64 Linux): each instruction of a Tape becomes a few
// SSE2 scalar instructions on its slots, so evaluating a tape costs no dispatch at all.
//
// The code is a template expansion, nothing else: every instruction is checked (its slots
// inside the tape, its operation known) before anything is emitted, and the only values a
// definition can put into the code are slot offsets and operation numbers. Layout:
//   push rbx; mov rbx, rdi            (rbx = the slots, kept across calls); xmm15 = sign mask
//   per instruction, into a register d, then movsd [dst], d (every result is stored):
//     ADD SUB MUL DIV : d = a; op d, b      SQ: d = a; mulsd d, d
//     NEG: d = a; xorpd d, mask            ABS: d = mask; andnpd d, a      SQRT: sqrtsd d, a
//     any other       : call native_detail::eval_other(slots, op, dst, a, b)  (libm, as the interpreter)
//   pop rbx; ret
// xmm0..xmm14 cache the slots last loaded or written (least recently used replaced, all
// forgotten at a call): an operand in a register is not loaded again, so a chain of
// operations does not wait for the store-to-load round trips. The results are bit for bit
// the interpreter's: the same IEEE operations in the same order (a + b as b + a only for
// the commutative + and *), the same library calls for everything else.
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
  // prefix [REX] 0F opc /r: xmm`reg` and the memory operand [rbx + 8 slot] (mod 10, rm 011).
  void op_mem(std::uint8_t prefix, std::uint8_t opc, int reg, std::int32_t slot) {
    b.push_back(prefix);
    if (reg >= 8) b.push_back(0x44);  // REX.R
    bytes({0x0F, opc, static_cast<std::uint8_t>(0x80 | ((reg & 7) << 3) | 3)});
    u32(static_cast<std::uint32_t>(slot) * 8u);
  }
  // prefix [REX] 0F opc /r: xmm`reg`, xmm`rm` (mod 11).
  void op_rr(std::uint8_t prefix, std::uint8_t opc, int reg, int rm) {
    b.push_back(prefix);
    if (reg >= 8 || rm >= 8) b.push_back(static_cast<std::uint8_t>(0x40 | ((reg >> 3) << 2) | (rm >> 3)));
    bytes({0x0F, opc, static_cast<std::uint8_t>(0xC0 | ((reg & 7) << 3) | (rm & 7))});
  }
  void sign_mask() {  // xmm15 = the sign bit (for NEG and ABS)
    bytes({0x48, 0xB8});  // mov rax, imm64
    u64(0x8000000000000000ull);
    bytes({0x66, 0x4C, 0x0F, 0x6E, 0xF8});  // movq xmm15, rax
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

// Which slot values xmm0..xmm14 hold (a cache: every result is stored to its slot all the
// same, so forgetting is always correct). xmm15 holds the sign mask.
struct Registers {
  static constexpr int kN = 15;
  std::int32_t slot[kN];
  std::uint32_t used[kN];
  std::vector<std::int8_t> of_slot;  // the register holding a slot's value, or -1
  std::uint32_t clock = 0;
  explicit Registers(int n_slots) : of_slot(static_cast<std::size_t>(n_slots), -1) {
    for (int r = 0; r < kN; ++r) slot[r] = -1, used[r] = 0;
  }
  void clear() {
    for (int r = 0; r < kN; ++r) {
      if (slot[r] >= 0) of_slot[slot[r]] = -1;
      slot[r] = -1;
      used[r] = 0;
    }
  }
  int find(std::int32_t s) const { return of_slot[s]; }
  void touch(int r) { used[r] = ++clock; }
  // The least recently used register other than `keep` (-1: none to keep).
  int victim(int keep) const {
    int best = -1;
    for (int r = 0; r < kN; ++r)
      if (r != keep && (best < 0 || used[r] < used[best])) best = r;
    return best;
  }
  // Register r now holds slot s (whatever held s before is stale: s was just written).
  void assign(int r, std::int32_t s) {
    if (const int old = of_slot[s]; old >= 0) slot[old] = -1;
    if (slot[r] >= 0) of_slot[slot[r]] = -1;
    slot[r] = s;
    of_slot[s] = static_cast<std::int8_t>(r);
    touch(r);
  }
};

bool emit(const Tape& t, Emitter& e) {
  // Slots are addressed as [rbx + 8 slot] with a 32-bit displacement.
  if (t.n_slots <= 0 || t.n_slots >= (1 << 28)) return false;
  const auto in_range = [&](std::int32_t s) { return s >= 0 && s < t.n_slots; };
  for (const Instruction& in : t.ins)
    if (!in_range(in.dst) || !in_range(in.a) || !in_range(in.b) ||
        static_cast<int>(in.op) > static_cast<int>(Op::SINCOS))
      return false;
  e.b.reserve(e.b.size() + t.ins.size() * 24 + 64);
  if (__builtin_cpu_supports("avx")) e.bytes({0xC5, 0xF8, 0x77});  // vzeroupper (no SSE/AVX transition)
  e.bytes({0x53});              // push rbx (also aligns the stack for the calls)
  e.bytes({0x48, 0x89, 0xFB});  // mov rbx, rdi
  e.sign_mask();
  Registers R(t.n_slots);
  // d = the value of slot a, in a register other than `keep`; returns d.
  auto fetch_into_new = [&](std::int32_t a, int keep) {
    const int d = R.victim(keep);
    if (const int ra = R.find(a); ra >= 0) {
      if (ra != d) e.op_rr(0x66, 0x28, d, ra);  // movapd d, ra
      R.touch(ra);
    } else {
      e.op_mem(0xF2, 0x10, d, a);  // movsd d, [a]
    }
    return d;
  };
  for (const Instruction& in : t.ins) {
    int d = -1;
    switch (in.op) {
      case Op::ADD:
      case Op::SUB:
      case Op::MUL:
      case Op::DIV: {
        const std::uint8_t opc = in.op == Op::ADD ? 0x58 : in.op == Op::SUB ? 0x5C : in.op == Op::MUL ? 0x59 : 0x5E;
        const bool commutes = in.op == Op::ADD || in.op == Op::MUL;
        std::int32_t x = in.a, y = in.b;  // d = x op y
        if (commutes && R.find(x) < 0 && R.find(y) >= 0) std::swap(x, y);
        const int ry = R.find(y);
        d = fetch_into_new(x, ry);
        if (ry >= 0) {
          e.op_rr(0xF2, opc, d, ry);
          R.touch(ry);
        } else {
          e.op_mem(0xF2, opc, d, y);
        }
        break;
      }
      case Op::SQ:
        d = fetch_into_new(in.a, -1);
        e.op_rr(0xF2, 0x59, d, d);  // mulsd d, d
        break;
      case Op::NEG:
        d = fetch_into_new(in.a, -1);
        e.op_rr(0x66, 0x57, d, 15);  // xorpd d, xmm15
        break;
      case Op::ABS: {
        int ra = R.find(in.a);
        if (ra < 0) {  // (andnpd's memory operand would be 16 bytes, aligned: a register)
          ra = R.victim(-1);
          e.op_mem(0xF2, 0x10, ra, in.a);  // movsd ra, [a]
          R.assign(ra, in.a);
        }
        R.touch(ra);
        d = R.victim(ra);
        e.op_rr(0x66, 0x28, d, 15);  // movapd d, xmm15
        e.op_rr(0x66, 0x55, d, ra);  // andnpd d, ra: ~sign & a
        break;
      }
      case Op::SQRT: {
        const int ra = R.find(in.a);
        d = R.victim(ra);
        if (ra >= 0) {
          e.op_rr(0xF2, 0x51, d, ra);  // sqrtsd d, ra
          R.touch(ra);
        } else {
          e.op_mem(0xF2, 0x51, d, in.a);  // sqrtsd d, [a]
        }
        break;
      }
      default:
        e.call_other(static_cast<std::int32_t>(in.op), in.dst, in.a, in.b);
        R.clear();      // the call preserves no xmm register
        e.sign_mask();  // nor the mask
        continue;
    }
    e.op_mem(0xF2, 0x11, d, in.dst);  // movsd [dst], d
    R.assign(d, in.dst);
  }
  e.bytes({0x5B, 0xC3});  // pop rbx; ret
  return true;
}

}  // namespace

bool build_native(Tape& t) {
  if (t.ins.empty()) return false;
  Emitter e;
  // The entry is 16 bytes into the mapping (int3 before it): a checker that reads a few
  // bytes before a called function (e.g. -fsanitize=function) stays inside the mapping.
  constexpr std::size_t kEntry = 16;
  try {
    e.b.assign(kEntry, 0xCC);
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
  t.native_entry = reinterpret_cast<void (*)(double*)>(static_cast<std::uint8_t*>(mem) + kEntry);
  return true;
}

#else

bool build_native(Tape&) { return false; }

#endif

}  // namespace liftmpc::expr
