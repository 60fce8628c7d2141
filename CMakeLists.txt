# Built by scikit-build-core during `pip install`: the compiled loop spacebot.sim._loop._core.
# The pure-Python package is installed as it is; see spacebot/sim/_loop/CMakeLists.txt.
cmake_minimum_required(VERSION 3.18)
project(spacebot LANGUAGES CXX)
add_subdirectory(spacebot/sim/_loop)

# The robot descriptions travel inside the package, so a non-editable install finds them too
# (spacebot.model.robot looks in the source tree's urdf/ first, then in spacebot/_urdf).
install(DIRECTORY urdf/ DESTINATION spacebot/_urdf FILES_MATCHING PATTERN "*.urdf" PATTERN "*.json")
