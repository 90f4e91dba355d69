//! The paper's method in f64, formula by formula; the CPU twins of the shaders:
//! - [`normal_field`]: formula (2) (shaders/include/normal_field.glsl)
//! - [`enlarged_triangle`]: formulas (4) and (5) (shaders/enlarged_triangle.geom)
//! - [`barycentric`]: the inside test (3), robust and the paper's side-length form
//! - [`footprint`]: the pixel's footprint on the plane, Jacobian and exact
//! - [`pattern`]: sample placement in the disk
//! - [`pixel`]: the per-pixel algorithm that puts them together
//! - [`shading`]: formula (1), Blinn-Phong, and the specaa lobe (shaders/include/shading.glsl)
//! - [`adaptive`]: the sample count of `--samples auto` (shaders/include/adaptive.glsl)
//! - [`walk`]: walking the mesh to the triangle a sample lands on (shaders/include/walk.glsl)
//! - [`albedo`]: the albedo texture at a sample over its share of the footprint
//!   (shaders/include/texture.glsl)
internal! {
    adaptive, albedo, barycentric, enlarged_triangle, footprint, normal_field, pattern, pixel,
    shading, walk,
}
