#include "liftmpc/fit/build_info.hpp"

#include <link.h>

#include <cstring>

#include "ceres_layout.hpp"

namespace liftmpc::fit {

BuildAbi fit_build_abi() { return LIFTMPC_THIS_BUILD_ABI(); }

std::string ceres_library_path() {
  std::string path;
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void* out) {
        const char* name = info->dlpi_name;
        if (name != nullptr && std::strstr(name, "/libceres.so") != nullptr) {
          *static_cast<std::string*>(out) = name;
          return 1;
        }
        return 0;
      },
      &path);
  return path;
}

std::string build_info_text() {
  std::string s;
#ifdef LIFTMPC_FIT_HAVE_VERIFY
  s += "solver_abi: " + to_string(solver_build_abi()) + "\n";
#else
  s += "solver_abi: (liftmpc-fit built without the solver)\n";
#endif
  s += "models_abi: " + to_string(models_build_abi()) + "\n";
  s += "fit_abi: " + to_string(fit_build_abi()) + "\n";
  const std::string lib = ceres_library_path();
  s += "ceres_library: " + (lib.empty() ? std::string("(not a loaded shared library)") : lib) + "\n";
  s += ceres_boundary_layout();
  return s;
}

}  // namespace liftmpc::fit
