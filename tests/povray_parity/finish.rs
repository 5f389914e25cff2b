//! One surface of the parity scene in both programs' terms: a POV-Ray `texture` (and
//! `interior`) and the penumbra material (or MTL material) of the same terms, and the texture
//! map a mapped surface reads.

use std::path::Path;

/// One surface: its pigment (or [`MAP`], bilinear, where `mapped`), and POV-Ray's ambient,
/// diffuse, phong, phong_size, reflection, transmit (the pigment's `rgbt`) and ior (its
/// `interior`).
pub struct Finish {
    pub pigment: [f64; 3],
    pub mapped: bool,
    pub ambient: f64,
    pub diffuse: f64,
    pub phong: f64,
    pub size: f64,
    /// The highlight is POV-Ray's `specular` with `roughness` 1/size (Blinn-Phong's
    /// ks·(N·H)^ns), not its `phong` (ks·(V·R)^ns).
    pub blinn: bool,
    pub reflection: f64,
    pub transmit: f64,
    pub ior: f64,
    /// The reflection is `reflection` times the Fresnel reflectance, and what passes is what it
    /// leaves (POV-Ray's `reflection { 0, r fresnel on }` with `conserve_energy`, penumbra's
    /// `fresnel = true`).
    pub fresnel: bool,
    /// POV-Ray's `emission`: the pigment times this, unlit (penumbra's ke).
    pub emission: f64,
    /// `transmit` is POV-Ray's `filter` instead (rgbf): what passes is tinted by the pigment,
    /// penumbra's kt = transmit·C.
    pub filter: bool,
}

impl Finish {
    /// POV-Ray's texture.
    pub fn pov(&self) -> String {
        if self.mapped {
            return format!(
                "texture {{ pigment {{ image_map {{ png \"{MAP}\" interpolate 2 }} }} finish {{ ambient {} diffuse {} }} }}",
                self.ambient, self.diffuse
            );
        }
        let c = self.pigment;
        let highlight = match self.blinn {
            true => format!("specular {} roughness {}", self.phong, 1.0 / self.size),
            false => format!("phong {} phong_size {}", self.phong, self.size),
        };
        let reflection = match self.fresnel {
            true => format!(
                "reflection {{ 0, {} fresnel on }} conserve_energy",
                self.reflection
            ),
            false => format!("reflection {{ {} }}", self.reflection),
        };
        format!(
            "texture {{ pigment {{ color {} <{}, {}, {}, {}> }} finish {{ ambient {} emission {} diffuse {} {highlight} {reflection} }} }} interior {{ ior {} }}",
            if self.filter { "rgbf" } else { "rgbt" },
            c[0],
            c[1],
            c[2],
            self.transmit,
            self.ambient,
            self.emission,
            self.diffuse,
            self.ior
        )
    }

    /// The MTL material of a mapped surface: its ambient and diffuse colours times [`MAP`].
    pub fn mtl(&self) -> String {
        let (a, d) = (self.ambient, self.diffuse);
        format!(
            "newmtl mapped\nKa {a} {a} {a}\nKd {d} {d} {d}\nKs 0 0 0\nmap_Ka {MAP}\nmap_Kd {MAP}\n"
        )
    }

    /// penumbra's material of the same terms (POV-Ray lets through `transmit` of the light and
    /// scales the pigment's ambient and diffuse by what it does not let through).
    pub fn toml(&self, name: &str) -> String {
        let scaled = |k: f64| {
            let c = self.pigment.map(|x| x * k * (1.0 - self.transmit));
            format!("[{}, {}, {}]", c[0], c[1], c[2])
        };
        format!(
            "[materials.{name}]\nka = {}\nke = {}\nkd = {}\nks = [{p}, {p}, {p}]\nns = {}\nspecular = \"{}\"\nkr = [{r}, {r}, {r}]\nkt = {}\nior = {}\nfresnel = {}\n",
            scaled(self.ambient),
            scaled(self.emission),
            scaled(self.diffuse),
            self.size,
            if self.blinn { "blinn-phong" } else { "phong" },
            {
                let t = self.transmit;
                let kt = self.pigment.map(|c| if self.filter { t * c } else { t });
                format!("[{}, {}, {}]", kt[0], kt[1], kt[2])
            },
            self.ior,
            self.fresnel,
            p = self.phong,
            r = self.reflection,
        )
    }
}

/// The texture map's file, written by [`texture`].
pub const MAP: &str = "map.png";

/// A 7 × 5 map of uneven colours, written into `dir`.
pub fn texture(dir: &Path) {
    let map = image::RgbImage::from_fn(7, 5, |x, y| {
        let h = (x * 73 + y * 151 + x * y * 31) % 256;
        image::Rgb([h as u8, (255 - h * 3 % 256) as u8, (x * 40 + y * 20) as u8])
    });
    map.save(dir.join(MAP)).unwrap();
}
