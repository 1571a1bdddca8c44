//! Writes the colour-model figures as PNGs: `cargo run -p prism-color --example figures [DIR]`.
use prism_color::raster::{DiagramConfig, chromaticity_diagram, cmy_model_image, hsv_model_image};
use prism_color::{DISPLAY_P3, REC2020, SRGB};

fn save(dir: &std::path::Path, name: &str, img: &prism_color::raster::Rgb8Image) {
    let path = dir.join(name);
    image::save_buffer(
        &path,
        &img.data,
        img.width,
        img.height,
        image::ColorType::Rgb8,
    )
    .expect("write PNG");
    println!("wrote {}", path.display());
}

fn main() {
    let dir = std::path::PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "target/color-figures".into()),
    );
    std::fs::create_dir_all(&dir).expect("create output folder");
    let cfg = DiagramConfig {
        gamuts: vec![SRGB, DISPLAY_P3, REC2020],
        ..DiagramConfig::default()
    };
    save(&dir, "cie.png", &chromaticity_diagram(&cfg));
    save(&dir, "hsv.png", &hsv_model_image(400));
    save(&dir, "cmy.png", &cmy_model_image(400));
}
