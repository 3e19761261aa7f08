vct_test(render_tests render
  analytic_test.cpp
  direct_vs_reference_test.cpp
  alpha_mask_test.cpp
  pixel_samples_test.cpp
  texture_footprint_test.cpp)
