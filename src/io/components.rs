//! Scalar arrays a file stores per component (`VX VY VZ`, `VelocityX VelocityY VelocityZ`,
//! `DISPL_X ...`), combined into vectors as ParaView's Exodus and CGNS readers do.

/// A variable of the file as the reader offers it: a scalar, or X/Y/Z components combined.
pub struct Variable {
    pub name: String,
    /// Each component's 0-based index among the file's variables of its kind.
    pub components: Vec<usize>,
}

/// Combine X/Y/Z-suffixed names into vectors, as ParaView does: `VX VY VZ` -> `V`, `DISPL_X ...` ->
/// `DISPL`; every other name stays a scalar. `dims` components make a vector (2 in a 2D file).
pub fn combine(names: &[String], dims: usize) -> Vec<Variable> {
    let suffixes = ['X', 'Y', 'Z'];
    let split = |n: &str| -> Option<(String, usize)> {
        let last = n.chars().last()?.to_ascii_uppercase();
        let k = suffixes.iter().position(|&s| s == last)?;
        Some((n[..n.len() - 1].to_string(), k))
    };
    let mut out: Vec<Variable> = Vec::new();
    let mut used = vec![false; names.len()];
    for i in 0..names.len() {
        if used[i] {
            continue;
        }
        if let Some((prefix, 0)) = split(&names[i]) {
            let base = prefix.trim_end_matches('_').to_string();
            let parts: Vec<Option<usize>> = (0..dims).map(|k| (0..names.len()).find(|&j| !used[j] && split(&names[j]) == Some((prefix.clone(), k)))).collect();
            if !base.is_empty() && parts.iter().all(Option::is_some) {
                let components: Vec<usize> = parts.into_iter().flatten().collect();
                components.iter().for_each(|&j| used[j] = true);
                out.push(Variable { name: base, components });
                continue;
            }
        }
        used[i] = true;
        out.push(Variable { name: names[i].clone(), components: vec![i] });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xyz_suffixed_names_combine_into_vectors_and_the_rest_stay_scalars() {
        let names: Vec<String> = ["VX", "VY", "VZ", "DISPL_X", "DISPL_Y", "DISPL_Z", "p", "X", "Y", "Z", "ax", "ay"].iter().map(|s| s.to_string()).collect();
        let v = combine(&names, 3);
        let shown: Vec<(&str, &[usize])> = v.iter().map(|v| (v.name.as_str(), v.components.as_slice())).collect();
        assert_eq!(shown, vec![("V", &[0, 1, 2][..]), ("DISPL", &[3, 4, 5][..]), ("p", &[6][..]), ("X", &[7][..]), ("Y", &[8][..]), ("Z", &[9][..]), ("ax", &[10][..]), ("ay", &[11][..])]);
        let v2 = combine(&names[10..], 2);
        assert_eq!(v2.len(), 1);
        assert_eq!(v2[0].name, "a");
    }

}
