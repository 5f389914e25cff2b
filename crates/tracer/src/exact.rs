//! Fixed-length arrays in a scene file, read strictly: `[f32; N]` from exactly N numbers (serde's
//! own arrays take the first N and let any more through, so `attenuation = [1, 0, 0, 5]` was
//! accepted). A wrong length is an error naming how many were expected and found, which the
//! parser locates at the value and names by its key.

use serde::de::{Deserialize, Deserializer, Error};

/// N numbers, exactly.
fn exactly<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f32; N], D::Error> {
    let v = Vec::<f32>::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| D::Error::invalid_length(n, &format!("an array of {N} numbers").as_str()))
}

/// Three numbers.
pub(crate) fn array3<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    exactly::<D, 3>(d)
}

/// Three numbers, when the key is given.
pub(crate) fn option3<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f32; 3]>, D::Error> {
    exactly::<D, 3>(d).map(Some)
}

/// Two numbers, when the key is given.
pub(crate) fn option2<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f32; 2]>, D::Error> {
    exactly::<D, 2>(d).map(Some)
}

/// Two arrays of three numbers, when the key is given.
pub(crate) fn option2x3<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<[[f32; 3]; 2]>, D::Error> {
    let rows = Vec::<Vec<f32>>::deserialize(d)?;
    let n = rows.len();
    let wrong = |what: &str| D::Error::invalid_length(n, &what);
    if n != 2 {
        return Err(wrong("two arrays of 3 numbers"));
    }
    let row = |r: &Vec<f32>| -> Result<[f32; 3], D::Error> {
        r.as_slice()
            .try_into()
            .map_err(|_| D::Error::invalid_length(r.len(), &"an array of 3 numbers"))
    };
    Ok(Some([row(&rows[0])?, row(&rows[1])?]))
}
