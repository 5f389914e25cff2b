//! An MTL library's text made ready for `tobj`, line for line: a colour of one value (`Kd 0.5`,
//! the MTL format's grey: g and b equal to r) written out as three, and every statement `tobj`
//! would refuse (or panic on) reported with its line and what it expected, where `tobj` says
//! only "material parse error": a colour of two values or none, a number that is missing or not
//! a number (`Ns`, `Ni`, `d`, and `Tr`, which penumbra reads), an illumination model that is
//! not a whole number from 0 to 255, a map without a file name, a material without a name.

/// The MTL text with one-value colours written as three; an error naming the first line
/// `tobj` could not read.
pub(crate) fn prepared(text: &str) -> Result<String, String> {
    let mut out = String::with_capacity(text.len() + 16);
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let key = words.next();
        let values: Vec<&str> = words.collect();
        let at = |what: String| format!("line {}: {what}", i + 1);
        match key {
            Some(k @ ("Ka" | "Kd" | "Ks" | "Ke")) => match values[..] {
                [r] => {
                    number(r).map_err(|found| at(format!("`{k}` expects numbers, {found}")))?;
                    out.push_str(&format!("{k} {r} {r} {r}"));
                }
                [_, _, _, ..] => {
                    for v in &values[..3] {
                        number(v).map_err(|found| at(format!("`{k}` expects numbers, {found}")))?;
                    }
                    out.push_str(line);
                }
                _ => {
                    return Err(at(format!(
                        "`{k}` expects 3 numbers (or 1, a grey), found {}",
                        values.len()
                    )));
                }
            },
            Some(k @ ("Ns" | "Ni" | "d" | "Tr")) => {
                let v = values
                    .first()
                    .ok_or_else(|| at(format!("`{k}` expects a number, found none")))?;
                number(v).map_err(|found| at(format!("`{k}` expects a number, {found}")))?;
                out.push_str(line);
            }
            Some("illum") => {
                let ok = values.first().is_some_and(|v| v.parse::<u8>().is_ok());
                if !ok {
                    let found = values.first().map_or("none".into(), |v| format!("`{v}`"));
                    return Err(at(format!(
                        "`illum` expects an illumination model, a whole number from 0 to 255, \
                         found {found}"
                    )));
                }
                out.push_str(line);
            }
            Some(
                k @ ("map_Ka" | "map_Kd" | "map_Ks" | "map_Bump" | "map_bump" | "map_Ns" | "map_ns"
                | "map_NS" | "bump" | "map_d"),
            ) if values.is_empty() => {
                return Err(at(format!("`{k}` expects a file name, found none")));
            }
            Some("newmtl") if values.is_empty() => {
                return Err(at("`newmtl` expects a material name, found none".into()));
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    Ok(out)
}

/// `Ok` when `v` reads as a number (as `tobj` reads it), else what was found.
fn number(v: &str) -> Result<(), String> {
    v.parse::<f32>()
        .map(drop)
        .map_err(|_| format!("found `{v}`"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn greys_are_written_as_three_and_each_unreadable_statement_names_its_line() {
        let ok = prepared("newmtl a\nKd 0.5\nKs 1 0.5 0.25\nNs 10\nillum 2\nmap_Kd a.png\n");
        assert_eq!(
            ok.unwrap(),
            "newmtl a\nKd 0.5 0.5 0.5\nKs 1 0.5 0.25\nNs 10\nillum 2\nmap_Kd a.png\n"
        );
        for (text, want) in [
            (
                "newmtl a\nKd 1 1\n",
                "line 2: `Kd` expects 3 numbers (or 1, a grey), found 2",
            ),
            (
                "newmtl a\nKs x y z\n",
                "line 2: `Ks` expects numbers, found `x`",
            ),
            (
                "newmtl a\n\nNs\n",
                "line 3: `Ns` expects a number, found none",
            ),
            (
                "newmtl a\nd abc\n",
                "line 2: `d` expects a number, found `abc`",
            ),
            ("newmtl a\nillum 2.5\n", "found `2.5`"),
            (
                "newmtl a\nillum\n",
                "line 2: `illum` expects an illumination model",
            ),
            (
                "newmtl a\nmap_Kd\n",
                "line 2: `map_Kd` expects a file name, found none",
            ),
            (
                "newmtl a\nbump   \n",
                "line 2: `bump` expects a file name, found none",
            ),
            (
                "newmtl\n",
                "line 1: `newmtl` expects a material name, found none",
            ),
        ] {
            let e = prepared(text).expect_err(text);
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn what_passes_the_check_tobj_reads() {
        for text in [
            "newmtl a\nKd 0.5\n",
            "newmtl a\nKa 1 2 3 4\nNi 1.5 extra\nillum 7\nTf 1 0 0\nbump -bm 0.5 b.png\n",
        ] {
            let p = prepared(text).expect(text);
            assert!(tobj::load_mtl_buf(&mut p.as_bytes()).is_ok(), "{text:?}");
        }
    }
}
