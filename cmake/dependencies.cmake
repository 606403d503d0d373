# Every dependency is a Debian package; scripts/setup.sh installs them.
find_package(PkgConfig REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(MPI COMPONENTS C)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

add_library(wetsilo_deps INTERFACE)
target_link_libraries(wetsilo_deps INTERFACE tomlplusplus::tomlplusplus CLI11::CLI11
  fmt::fmt nlohmann_json::nlohmann_json Threads::Threads PkgConfig::CAIRO)
if(MPI_C_FOUND)
  target_link_libraries(wetsilo_deps INTERFACE MPI::MPI_C)
  target_compile_definitions(wetsilo_deps INTERFACE WETSILO_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()
