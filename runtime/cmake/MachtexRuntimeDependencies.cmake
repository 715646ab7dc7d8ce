# The core runtime's only dependencies, as the targets glm::glm and Threads::Threads: found here
# unless a parent project found them already. Included by the machtex build
# (cmake/MachtexDependencies.cmake) and by runtime/CMakeLists.txt, which is all a project that
# adds runtime/ as a subdirectory needs.

if(NOT TARGET Threads::Threads)
  find_package(Threads REQUIRED)
endif()
if(NOT TARGET glm::glm)
  find_package(glm REQUIRED)
  if(NOT TARGET glm::glm)  # a GLM config that sets GLM_INCLUDE_DIRS only
    add_library(glm::glm INTERFACE IMPORTED)
    target_include_directories(glm::glm INTERFACE ${GLM_INCLUDE_DIRS})
  endif()
endif()
