vct_test(image_tests unit image_io_test.cpp metrics_test.cpp)
# The tests write EXR/HDR/grey PNG fixtures directly, which vct_lib links only privately.
target_link_libraries(image_tests PRIVATE OpenEXR::OpenEXR PkgConfig::stb)
