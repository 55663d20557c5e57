//! Connected groups of a graph given by neighbour lists (union–find with path halving).

use super::Neighbours;

/// The number of connected groups of `nb`'s graph, and each agent's group label
/// (the smallest agent index in its group) written into `label`.
pub fn components(nb: &Neighbours, label: &mut Vec<u32>) -> usize {
    let n = nb.len();
    label.clear();
    label.extend(0..n as u32);
    fn find(p: &mut [u32], mut a: u32) -> u32 {
        while p[a as usize] != a {
            p[a as usize] = p[p[a as usize] as usize];
            a = p[a as usize];
        }
        a
    }
    for a in 0..n {
        for &b in nb.of(a) {
            let (ra, rb) = (find(label, a as u32), find(label, b));
            if ra != rb {
                let (lo, hi) = (ra.min(rb), ra.max(rb));
                label[hi as usize] = lo;
            }
        }
    }
    let mut groups = 0;
    for a in 0..n {
        let r = find(label, a as u32);
        label[a] = r;
        if r == a as u32 {
            groups += 1;
        }
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_clusters_and_a_loner_are_three_groups() {
        let pts = [
            [0.0, 0.0],
            [50.0, 0.0],
            [1000.0, 0.0],
            [100.0, 0.0],
            [1040.0, 0.0],
            [5000.0, 0.0],
        ];
        let mut nb = Neighbours::default();
        nb.build(&pts, 60.0);
        let mut label = Vec::new();
        assert_eq!(components(&nb, &mut label), 3);
        assert_eq!(label, vec![0, 0, 2, 0, 2, 5]);
        nb.build(&pts, 1e9);
        assert_eq!(components(&nb, &mut label), 1);
    }
}
