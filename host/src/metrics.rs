//! Image comparison: max abs diff, RMSE, PSNR, fractions within 1/255 and 2/255. (Filled in.)
