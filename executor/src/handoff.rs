//! A lock-free triple buffer: one writer publishes values, one reader takes the newest,
//! neither ever blocks or allocates. The policy hand-off between the MPC thread and the
//! feedback loop in real-time mode.

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicU8, Ordering};

/// Bit set in the shared index when the middle slot holds a value the reader has not taken.
const FRESH: u8 = 0b100;
const INDEX: u8 = 0b011;

/// Three slots: the writer owns one, the reader owns one, the middle one is exchanged
/// atomically.
pub(crate) struct TripleBuffer<T> {
    slots: [UnsafeCell<T>; 3],
    middle: AtomicU8,
}

// Safety: each slot is accessed by at most one side at a time — the writer only touches the
// slot index it holds, the reader only the one it holds, and ownership of the middle slot
// moves only through the atomic swap (AcqRel orders the slot contents with the index).
unsafe impl<T: Send> Sync for TripleBuffer<T> {}

impl<T: Copy> TripleBuffer<T> {
    pub(crate) fn new(initial: T) -> Self {
        Self {
            slots: [
                UnsafeCell::new(initial),
                UnsafeCell::new(initial),
                UnsafeCell::new(initial),
            ],
            middle: AtomicU8::new(1),
        }
    }

    /// Splits into the writer (holding slot 0) and the reader (holding slot 2).
    pub(crate) fn split(&self) -> (Writer<'_, T>, Reader<'_, T>) {
        (
            Writer {
                buffer: self,
                slot: 0,
            },
            Reader {
                buffer: self,
                slot: 2,
            },
        )
    }
}

/// The publishing side.
pub(crate) struct Writer<'a, T> {
    buffer: &'a TripleBuffer<T>,
    slot: u8,
}

impl<T: Copy> Writer<'_, T> {
    /// Publishes `value` (overwriting one the reader has not taken yet).
    pub(crate) fn publish(&mut self, value: &T) {
        // Safety: `self.slot` is owned by the writer (see the Sync impl).
        unsafe { *self.buffer.slots[self.slot as usize].get() = *value };
        let previous = self.buffer.middle.swap(self.slot | FRESH, Ordering::AcqRel);
        self.slot = previous & INDEX;
    }
}

/// The consuming side.
pub(crate) struct Reader<'a, T> {
    buffer: &'a TripleBuffer<T>,
    slot: u8,
}

impl<T: Copy> Reader<'_, T> {
    /// The newest published value, if one arrived since the last call.
    pub(crate) fn take(&mut self) -> Option<T> {
        if self.buffer.middle.load(Ordering::Acquire) & FRESH == 0 {
            return None;
        }
        let previous = self.buffer.middle.swap(self.slot, Ordering::AcqRel);
        self.slot = previous & INDEX;
        // Safety: the swap handed this slot to the reader.
        Some(unsafe { *self.buffer.slots[self.slot as usize].get() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reader_sees_the_newest_value_once() {
        let buffer = TripleBuffer::new(0u64);
        let (mut w, mut r) = buffer.split();
        assert_eq!(r.take(), None);
        w.publish(&1);
        w.publish(&2);
        assert_eq!(r.take(), Some(2));
        assert_eq!(r.take(), None);
        w.publish(&3);
        assert_eq!(r.take(), Some(3));
    }

    #[test]
    fn concurrent_values_are_never_torn_and_never_go_back() {
        // A value is a pair (n, n·7): a torn read would break the relation.
        let buffer = TripleBuffer::new((0u64, 0u64));
        let (mut w, mut r) = buffer.split();
        std::thread::scope(|s| {
            s.spawn(move || {
                for n in 1..=200_000u64 {
                    w.publish(&(n, n * 7));
                }
            });
            let mut last = 0;
            while last < 200_000 {
                if let Some((n, m)) = r.take() {
                    assert_eq!(m, n * 7);
                    assert!(n > last, "went back from {last} to {n}");
                    last = n;
                }
            }
        });
    }
}
