//! How the particles are coloured: by contact chains, by aligned chains, or both.
//!
//! The analysis finds two chain graphs ([`crate::analysis`]): *contact chains* (bonds where the
//! shells overlap) and *aligned chains* (bonds where the surface gap is below the aligned-gap
//! threshold and the bond lies within an angle of the field, touching or not). A double layer
//! above its critical charge opens the contacts while the particles stay lined up a few
//! nanometres apart: the paper's "chains without contacts". Colouring by contacts alone turns
//! those chains grey; the aligned colouring keeps them visible.
//!
//! | mode      | contact chain            | aligned chain, bonds open  | singlet |
//! |-----------|--------------------------|----------------------------|---------|
//! | `contact` | its chain's colour       | grey                       | grey    |
//! | `aligned` | its aligned chain's colour (contact or not)           || grey    |
//! | `both`    | its aligned chain's colour, saturated | the same hue, pale | grey  |
//!
//! In `both` the hue is the aligned chain's identity ([`super::chain_identity`]), so a chain keeps
//! its hue when its contacts open and only turns pale; a particle in contact but in no aligned
//! chain (a contact bond across the field) keeps its contact chain's colour. Colours are sRGB.

use super::chain_identity::{ChainId, SINGLET_COLOR, chain_color, open_chain_color};

/// Which chains give the particles their colours (`--colour-by`, the `a` key cycles).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ChainColouring {
    /// Contact chains in their colours, everything else grey.
    Contact,
    /// Aligned chains in their colours (in contact or not), singlets grey.
    Aligned,
    /// Contact chains saturated, aligned chains without contact pale in the same hue, singlets
    /// grey.
    #[default]
    Both,
}

impl ChainColouring {
    /// The mode after this one: contact, aligned, both, contact, ...
    pub fn next(self) -> Self {
        match self {
            Self::Contact => Self::Aligned,
            Self::Aligned => Self::Both,
            Self::Both => Self::Contact,
        }
    }

    /// The flag value naming this mode.
    pub fn name(self) -> &'static str {
        match self {
            Self::Contact => "contact",
            Self::Aligned => "aligned",
            Self::Both => "both",
        }
    }

    /// The legend document (markdown) for this mode.
    pub fn legend(self) -> String {
        let meaning = match self {
            Self::Contact => {
                "- **coloured**: a contact chain (shells overlap), one colour per chain\n\
                 - **grey**: no contact (aligned chains without contact are grey too)\n"
            }
            Self::Aligned => {
                "- **coloured**: an aligned chain (gap below the aligned threshold, along the \
                 field), in contact or not, one colour per chain\n\
                 - **grey**: in no aligned chain\n"
            }
            Self::Both => {
                "- **saturated**: in contact, coloured by its aligned chain\n\
                 - **pale, same hue**: an aligned chain whose contacts are open (chains without \
                 contacts)\n\
                 - **grey**: a singlet\n"
            }
        };
        format!(
            "# Colours: by {} chains\n\n{meaning}\n\
             The `a` key cycles contact / aligned / both (`--colour-by`).\n",
            self.name()
        )
    }

    /// The colour of every particle from its contact chain and its aligned chain (`None`: not
    /// in one). A missing aligned labelling (empty slice) counts as no aligned chain.
    pub fn colours(self, contact: &[Option<ChainId>], aligned: &[Option<ChainId>]) -> Vec<[u8; 3]> {
        (0..contact.len())
            .map(|i| {
                let aligned = aligned.get(i).copied().flatten();
                match (self, contact[i], aligned) {
                    (Self::Contact, c, _) => chain_color(c),
                    (Self::Aligned, _, a) => chain_color(a),
                    (Self::Both, Some(_), Some(a)) => chain_color(Some(a)),
                    (Self::Both, Some(c), None) => chain_color(Some(c)),
                    (Self::Both, None, Some(a)) => open_chain_color(a),
                    (Self::Both, None, None) => SINGLET_COLOR,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_modes_cycle_through_all_three() {
        let mut mode = ChainColouring::default();
        assert_eq!(mode, ChainColouring::Both);
        let mut seen = Vec::new();
        for _ in 0..3 {
            mode = mode.next();
            seen.push(mode.name());
        }
        assert_eq!(seen, ["contact", "aligned", "both"]);
    }

    #[test]
    fn open_aligned_chains_stay_coloured_only_where_aligned_counts() {
        let (c, a) = (Some(ChainId(7)), Some(ChainId(3)));
        // Particle 0: in contact and aligned; 1: aligned, contacts open; 2: contact across the
        // field; 3: singlet.
        let contact = [c, None, Some(ChainId(8)), None];
        let aligned = [a, a, None, None];
        let grey = SINGLET_COLOR;
        assert_eq!(
            ChainColouring::Contact.colours(&contact, &aligned),
            [chain_color(c), grey, chain_color(Some(ChainId(8))), grey]
        );
        assert_eq!(
            ChainColouring::Aligned.colours(&contact, &aligned),
            [chain_color(a), chain_color(a), grey, grey]
        );
        assert_eq!(
            ChainColouring::Both.colours(&contact, &aligned),
            [
                chain_color(a),
                open_chain_color(ChainId(3)),
                chain_color(Some(ChainId(8))),
                grey
            ]
        );
        // Without aligned labels every mode but `contact` has only contact chains to show.
        assert_eq!(
            ChainColouring::Both.colours(&contact, &[]),
            [chain_color(c), grey, chain_color(Some(ChainId(8))), grey]
        );
    }

    #[test]
    fn every_legend_names_its_mode_and_the_key() {
        for mode in [
            ChainColouring::Contact,
            ChainColouring::Aligned,
            ChainColouring::Both,
        ] {
            let legend = mode.legend();
            assert!(
                legend.contains(&format!("by {} chains", mode.name())),
                "{legend}"
            );
            assert!(legend.contains("`a` key"), "{legend}");
        }
        assert!(ChainColouring::Both.legend().contains("pale"));
    }
}
