add_library(aos_common STATIC
  error.cpp
  atomic_file.cpp
  text_file.cpp
  stop_signal.cpp
  item_journal.cpp
  output_lock.cpp
)
target_include_directories(aos_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_common PRIVATE aos_warnings)

# The processes of one job (docs/scaling.md): MPI lives in this one translation unit.
add_library(aos_distributed STATIC distributed.cpp)
target_include_directories(aos_distributed PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aos_distributed PRIVATE aos_warnings)
if(AOS_MPI)
  target_compile_definitions(aos_distributed PRIVATE AOS_HAVE_MPI=1)
  target_link_libraries(aos_distributed PRIVATE MPI::MPI_CXX)
endif()
