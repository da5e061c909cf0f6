add_library(aos_common STATIC
  error.cpp
  atomic_file.cpp
  text_file.cpp
)
target_include_directories(aos_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_common PRIVATE aos_warnings)
