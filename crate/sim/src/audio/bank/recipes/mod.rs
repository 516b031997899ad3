//! The recipes: one module per sound family, and the table that names each recipe with its
//! family, cluster and split.

mod alarm;
mod animal;
mod click;
mod engine;
mod impact;
mod instrument;
mod noise;
mod percussion;
mod tone;
mod voice;
mod water;

use super::synth::Synth;
use super::{SoundFamily, SoundSplit};
use alarm::{
    alarm_beep, alarm_bell, buzzer, car_alarm, reversing_beeper, siren_two_tone, siren_wail, siren_yelp,
    smoke_alarm_chirp,
};
use animal::{
    bee_buzz, bird_chirp, bird_trill, cat_meow, cow_moo, cricket, crow_caw, cuckoo, dog_bark, duck_quack, frog_croak,
    mosquito_whine, owl_hoot, sheep_bleat, wolf_howl,
};
use click::{clock_tick, geiger_counter, metronome, ratchet, typing};
use engine::{
    car_engine_idle, circular_saw, desk_fan, diesel_truck, electric_motor, helicopter, jackhammer, mains_hum,
    motorcycle_rev, power_drill, vacuum_cleaner,
};
use impact::{bouncing_ball, coins_jingle, door_knock, door_slam, footsteps, glass_clink, hammer_nail, ping_pong};
use instrument::{
    bass_pluck, bell_fm, cello_bowed, church_bell, clarinet, flute, guitar_pluck, harp_arpeggio, marimba, music_box,
    organ_chord, piano_note, trumpet, violin_bowed, wind_chimes, xylophone,
};
use noise::{applause, brown_noise, fire_crackle, pink_noise, radio_static, steam_hiss, white_noise, wind_gusts};
use percussion::{bongo, cowbell, cymbal_crash, drum_beat, shaker, snare_roll};
use tone::{
    busy_signal, dial_tone, dtmf_digits, fm_chirp, laser_zap, phone_ring, sonar_ping, sweep_exponential, sweep_linear,
};
use voice::{
    child_voice_babble, crowd_babble, female_voice_babble, humming, laughter, male_voice_babble, singing_vowel, whisper,
};
use water::{babbling_brook, boiling_water, ocean_wave, pouring_water, rain, running_tap, water_drips};

/// One row of the table: a recipe and its category's metadata.
pub(super) struct Entry {
    pub(super) name: &'static str,
    pub(super) family: SoundFamily,
    pub(super) cluster: &'static str,
    pub(super) split: SoundSplit,
    pub(super) synth: fn(&mut Synth),
}

// ---------------------------------------------------------------------------------------------
// The table: name (= synthesis function), family, cluster, split.
//
// Splits follow SoundSpaces' 73 / 11 / 18 of 102 and hold out whole clusters, one or two per
// family, so that every family still has training sounds:
//   val  (11): music_box, cowbell, smoke_alarm_chirp, vacuum_cleaner, boiling_water, glass_clink,
//              steam_hiss, laughter, duck_quack, geiger_counter, laser_zap
//   test (18): violin/cello (bowed_string), wind_chimes, bongo, buzzer, helicopter, jackhammer,
//              pouring_water, coins_jingle, bouncing_ball/ping_pong (bounce), fire_crackle,
//              whisper, owl_hoot/cuckoo (hooting_bird), sheep_bleat, ratchet, phone_ring
// ---------------------------------------------------------------------------------------------

macro_rules! table {
    ($($name:ident, $family:ident, $cluster:literal, $split:ident;)*) => {
        pub(super) const TABLE: &[Entry] = &[$(Entry {
            name: stringify!($name),
            family: SoundFamily::$family,
            cluster: $cluster,
            split: SoundSplit::$split,
            synth: $name,
        },)*];
    };
}

table! {
    guitar_pluck, Instrument, "plucked_string", Train;
    bass_pluck, Instrument, "plucked_string", Train;
    harp_arpeggio, Instrument, "plucked_string", Train;
    bell_fm, Instrument, "bell", Train;
    church_bell, Instrument, "bell", Train;
    wind_chimes, Instrument, "chimes", Test;
    organ_chord, Instrument, "organ", Train;
    violin_bowed, Instrument, "bowed_string", Test;
    cello_bowed, Instrument, "bowed_string", Test;
    marimba, Instrument, "mallet", Train;
    xylophone, Instrument, "mallet", Train;
    flute, Instrument, "flute", Train;
    clarinet, Instrument, "reed", Train;
    trumpet, Instrument, "brass", Train;
    piano_note, Instrument, "piano", Train;
    music_box, Instrument, "music_box", Val;

    drum_beat, Percussion, "drum_kit", Train;
    snare_roll, Percussion, "drum_kit", Train;
    bongo, Percussion, "hand_drum", Test;
    shaker, Percussion, "shaker", Train;
    cowbell, Percussion, "cowbell", Val;
    cymbal_crash, Percussion, "cymbal", Train;

    siren_wail, Alarm, "siren", Train;
    siren_yelp, Alarm, "siren", Train;
    siren_two_tone, Alarm, "siren", Train;
    car_alarm, Alarm, "siren", Train;
    alarm_beep, Alarm, "beeper", Train;
    reversing_beeper, Alarm, "beeper", Train;
    smoke_alarm_chirp, Alarm, "piezo_chirp", Val;
    buzzer, Alarm, "buzzer", Test;
    alarm_bell, Alarm, "alarm_bell", Train;

    car_engine_idle, Engine, "combustion_engine", Train;
    motorcycle_rev, Engine, "combustion_engine", Train;
    diesel_truck, Engine, "combustion_engine", Train;
    electric_motor, Engine, "electric_motor", Train;
    power_drill, Engine, "power_tool", Train;
    circular_saw, Engine, "power_tool", Train;
    desk_fan, Engine, "fan", Train;
    vacuum_cleaner, Engine, "vacuum", Val;
    mains_hum, Engine, "hum", Train;
    helicopter, Engine, "rotor", Test;
    jackhammer, Engine, "jackhammer", Test;

    running_tap, Water, "running_water", Train;
    babbling_brook, Water, "running_water", Train;
    water_drips, Water, "drips", Train;
    rain, Water, "rain", Train;
    pouring_water, Water, "pouring", Test;
    boiling_water, Water, "boiling", Val;
    ocean_wave, Water, "waves", Train;

    door_knock, Impact, "knock", Train;
    hammer_nail, Impact, "hammer", Train;
    footsteps, Impact, "footsteps", Train;
    bouncing_ball, Impact, "bounce", Test;
    ping_pong, Impact, "bounce", Test;
    glass_clink, Impact, "glass", Val;
    door_slam, Impact, "slam", Train;
    coins_jingle, Impact, "coins", Test;

    pink_noise, Noise, "colored_noise", Train;
    brown_noise, Noise, "colored_noise", Train;
    white_noise, Noise, "colored_noise", Train;
    wind_gusts, Noise, "wind", Train;
    fire_crackle, Noise, "fire", Test;
    steam_hiss, Noise, "hiss", Val;
    radio_static, Noise, "static", Train;
    applause, Noise, "applause", Train;

    male_voice_babble, Voice, "speech", Train;
    female_voice_babble, Voice, "speech", Train;
    child_voice_babble, Voice, "speech", Train;
    whisper, Voice, "whisper", Test;
    crowd_babble, Voice, "crowd", Train;
    singing_vowel, Voice, "singing", Train;
    laughter, Voice, "laughter", Val;
    humming, Voice, "singing", Train;

    bird_chirp, Animal, "songbird", Train;
    bird_trill, Animal, "songbird", Train;
    dog_bark, Animal, "dog", Train;
    cat_meow, Animal, "cat", Train;
    frog_croak, Animal, "frog", Train;
    cricket, Animal, "cricket", Train;
    owl_hoot, Animal, "hooting_bird", Test;
    cuckoo, Animal, "hooting_bird", Test;
    crow_caw, Animal, "crow", Train;
    bee_buzz, Animal, "buzzing_insect", Train;
    mosquito_whine, Animal, "buzzing_insect", Train;
    cow_moo, Animal, "cattle", Train;
    duck_quack, Animal, "duck", Val;
    sheep_bleat, Animal, "sheep", Test;
    wolf_howl, Animal, "howl", Train;

    clock_tick, Click, "ticking", Train;
    metronome, Click, "ticking", Train;
    typing, Click, "typing", Train;
    geiger_counter, Click, "geiger", Val;
    ratchet, Click, "ratchet", Test;

    sweep_linear, Tone, "sweep", Train;
    sweep_exponential, Tone, "sweep", Train;
    fm_chirp, Tone, "chirp", Train;
    phone_ring, Tone, "phone_ring", Test;
    dial_tone, Tone, "telephone_tone", Train;
    busy_signal, Tone, "telephone_tone", Train;
    dtmf_digits, Tone, "dtmf", Train;
    sonar_ping, Tone, "ping", Train;
    laser_zap, Tone, "zap", Val;
}
