//! "Did you mean": the known name closest to a mistyped one, for the config's messages
//! about unknown keys, parameters, variables and kinds.

/// The most edits a suggestion may be away from the word given.
const MOST_EDITS: usize = 2;

/// The candidate closest to `word`: one that differs only in case, else the one fewest
/// edits away (insertions, deletions, substitutions, swaps of two neighbours), at most
/// [`MOST_EDITS`] and fewer than half the longer word's length (so that `L` suggests no
/// `m`). The first in `candidates`' order wins a tie; `word` itself is never suggested.
pub fn closest<'c>(word: &str, candidates: impl IntoIterator<Item = &'c str>) -> Option<&'c str> {
    let lower = word.to_lowercase();
    let mut best: Option<(usize, &'c str)> = None;
    for candidate in candidates {
        if candidate == word {
            continue;
        }
        let d = if candidate.to_lowercase() == lower {
            0
        } else {
            edit_distance(word, candidate)
        };
        let longer = word.chars().count().max(candidate.chars().count());
        if d > MOST_EDITS || (d > 0 && 2 * d >= longer) {
            continue;
        }
        if best.is_none_or(|(b, _)| d < b) {
            best = Some((d, candidate));
        }
    }
    best.map(|(_, c)| c)
}

/// `; did you mean 'name'?` to append to a message about `word`, or nothing.
pub fn did_you_mean<'c>(word: &str, candidates: impl IntoIterator<Item = &'c str>) -> String {
    closest(word, candidates).map_or_else(String::new, |c| format!("; did you mean '{c}'?"))
}

/// Edits from `a` to `b`: insertions, deletions, substitutions and swaps of two
/// neighbouring characters (the optimal string alignment distance).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let width = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * width];
    for (j, cell) in d.iter_mut().enumerate().take(width) {
        *cell = j;
    }
    for i in 1..=a.len() {
        d[i * width] = i;
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[(i - 1) * width + j] + 1)
                .min(d[i * width + j - 1] + 1)
                .min(d[(i - 1) * width + j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[(i - 2) * width + j - 2] + 1);
            }
            d[i * width + j] = best;
        }
    }
    d[a.len() * width + b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("", ""), 0);
        assert_eq!(edit_distance("", "run"), 3);
        assert_eq!(edit_distance("chek", "check"), 1);
        assert_eq!(edit_distance("stpo_time", "stop_time"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("v_x_kp", "v_x_kph"), 1);
    }

    #[test]
    fn the_closest_known_name_is_suggested() {
        let names = ["v_x", "v_x_kph", "m", "l_f", "l_r"];
        assert_eq!(closest("v_x_kp", names), Some("v_x_kph"));
        assert_eq!(closest("vx", names), Some("v_x"));
        assert_eq!(closest("lf", names), Some("l_f"));
        assert_eq!(
            closest("stpo_time", ["start_time", "stop_time"]),
            Some("stop_time")
        );
        assert_eq!(
            closest("Stop_Time", ["start_time", "stop_time"]),
            Some("stop_time")
        );
        assert_eq!(closest("M", names), Some("m"));
    }

    #[test]
    fn nothing_far_is_suggested() {
        assert_eq!(closest("L", ["m", "a"]), None);
        assert_eq!(closest("kp", ["ki"]), None);
        assert_eq!(closest("banana", ["stop_time", "step_size"]), None);
        assert_eq!(closest("x", []), None);
        assert_eq!(closest("m", ["m"]), None);
    }

    #[test]
    fn the_suffix_of_a_message() {
        assert_eq!(did_you_mean("sweeep", ["sweep"]), "; did you mean 'sweep'?");
        assert_eq!(did_you_mean("zzz", ["sweep"]), "");
    }
}
