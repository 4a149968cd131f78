//! The futex wake-up inside iceoryx2: an event concept whose trigger is one
//! word in the listener's shared management segment, set by a notifier and
//! slept on with `futex(2)`, and [`FutexService`], iceoryx2's `ipc` service
//! with that concept in place of its unix-datagram socket. Everything else
//! (publish-subscribe, the management segments, node monitoring, dead-node
//! clean-up, the domain prefix) is `ipc`'s own; iceoryx2's generic event
//! (`iceoryx2_cal::event::common::EventImpl`) keeps its lost-wake-up
//! protocol (the notified state and the event counters) on top.
//!
//! One hop costs one `FUTEX_WAKE` and one `FUTEX_WAIT`, as the operating
//! system's floor does ([`super::futex`]), against about ten system calls
//! over the socket. The concept has no file descriptor, so no WaitSet:
//! nothing in the stack uses one.
//!
//! iceoryx2-cal and the service's internal trait are not covered by
//! semantic versioning: the versions are pinned (`=0.10.0`) and this module
//! is re-checked on every upgrade.
#![allow(unsafe_code)]

use std::fmt;
use std::marker::PhantomData;
use std::mem::MaybeUninit;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_cal::dynamic_storage::{DynamicStorage, posix_shared_memory};
use iceoryx2_cal::event::common::EventImpl;
use iceoryx2_cal::event::event_state::EventState;
use iceoryx2_cal::event::event_state::counting_bit_set::RelocatableCountingBitSet;
use iceoryx2_cal::event::trigger::{Configuration, HandlerInterface, State, WaiterInterface};
use iceoryx2_cal::event::{
    FileName, ListenerCreateError, ListenerWaitError, NotifierNotifyError, NotifierOpenError, Path,
};
use iceoryx2_cal::named_concept::{NamedConceptPathHintRemoveError, NamedConceptRemoveError};

/// The trigger's state in the listener's management segment: 1 while a
/// wake-up is pending.
#[derive(Debug)]
#[repr(C)]
pub struct FutexWord {
    pending: AtomicU32,
}

// SAFETY: one 32-bit integer, the same layout in every process that maps
// the segment; no pointers.
unsafe impl ZeroCopySend for FutexWord {}

/// The notifier's side: the listener's word, in the notifier's own mapping
/// of the segment (which the generic handle drops after this).
pub struct FutexHandle<E, S> {
    word: NonNull<AtomicU32>,
    kinds: PhantomData<(E, S)>,
}

/// The listener's side.
pub struct FutexWaiter<E, S> {
    word: NonNull<AtomicU32>,
    kinds: PhantomData<(E, S)>,
}

macro_rules! trigger_end {
    ($end:ident) => {
        // SAFETY: the word is an atomic in shared memory, safe to use from
        // any thread; the mapping outlives the end (see the type's doc).
        unsafe impl<E, S> Send for $end<E, S> {}
        // SAFETY: as above.
        unsafe impl<E, S> Sync for $end<E, S> {}

        impl<E, S> fmt::Debug for $end<E, S> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{} {{ pending: {} }}", stringify!($end), self.word().load(Ordering::Relaxed))
            }
        }

        impl<E, S> Abandonable for $end<E, S> {
            unsafe fn abandon_in_place(_this: NonNull<Self>) {}
        }

        impl<E, S> $end<E, S> {
            fn new(word: &AtomicU32) -> Self {
                Self { word: NonNull::from(word), kinds: PhantomData }
            }

            fn word(&self) -> &AtomicU32 {
                // SAFETY: points into the segment the generic end maps for
                // as long as this end lives (it drops this end first).
                unsafe { self.word.as_ref() }
            }
        }
    };
}
trigger_end!(FutexHandle);
trigger_end!(FutexWaiter);

impl<E: EventState, S: DynamicStorage<State<E, FutexWord>>> HandlerInterface<E, FutexWord, S> for FutexHandle<E, S> {
    fn open(_: &FileName, _: &Configuration, mgmt: &FutexWord) -> Result<Self, NotifierOpenError> {
        Ok(Self::new(&mgmt.pending))
    }

    /// Sets the word; wakes the listener only if it was clear (were it set,
    /// the listener is not asleep on it: `FUTEX_WAIT` sleeps only while it
    /// is clear, and whoever set it woke the sleeper).
    fn notify(&self) -> Result<(), NotifierNotifyError> {
        let word = self.word();
        if word.swap(1, Ordering::Release) == 0 {
            super::futex::wake(word, 1);
        }
        Ok(())
    }
}

impl<E, S> FutexWaiter<E, S> {
    /// Takes a pending wake-up, or sleeps until one comes or `timeout`
    /// passes (a timeout is not an error: the generic wait reports what it
    /// drained).
    fn wait_for(&self, timeout: Option<Duration>) -> Result<(), ListenerWaitError> {
        let word = self.word();
        let deadline = timeout.map(|t| super::os::monotonic_ns().saturating_add(t.as_nanos() as u64));
        loop {
            if word.swap(0, Ordering::Acquire) == 1 {
                return Ok(());
            }
            let left = match deadline {
                None => None,
                Some(deadline) => match deadline.checked_sub(super::os::monotonic_ns()) {
                    None | Some(0) => return Ok(()),
                    Some(left) => Some(Duration::from_nanos(left)),
                },
            };
            match super::futex::wait_while(word, 0, left) {
                Ok(()) | Err(libc::EAGAIN | libc::ETIMEDOUT) => {}
                Err(libc::EINTR) => return Err(ListenerWaitError::InterruptSignal),
                Err(_) => return Err(ListenerWaitError::InternalFailure),
            }
        }
    }
}

impl<E: EventState, S: DynamicStorage<State<E, FutexWord>>> WaiterInterface<E, FutexWord, S> for FutexWaiter<E, S> {
    const IS_FILE_DESCRIPTOR_BASED: bool = false;

    /// Nothing lives outside the management segment, which the generic
    /// event removes itself.
    unsafe fn remove(_: &FileName, _: &Configuration) -> Result<bool, NamedConceptRemoveError> {
        Ok(true)
    }

    fn remove_path_hint(_: &Path) -> Result<(), NamedConceptPathHintRemoveError> {
        Ok(())
    }

    fn create(_: &FileName, _: &Configuration, mgmt: &mut MaybeUninit<FutexWord>) -> Result<Self, ListenerCreateError> {
        let mgmt = mgmt.write(FutexWord { pending: AtomicU32::new(0) });
        Ok(Self::new(&mgmt.pending))
    }

    fn try_wait(&self) -> Result<(), ListenerWaitError> {
        self.word().swap(0, Ordering::Acquire);
        Ok(())
    }

    fn timed_wait(&self, timeout: Duration) -> Result<(), ListenerWaitError> {
        self.wait_for(Some(timeout))
    }

    fn blocking_wait(&self) -> Result<(), ListenerWaitError> {
        self.wait_for(None)
    }

    fn empty_buffer(&self) -> Result<(), ListenerWaitError> {
        self.try_wait()
    }
}

type FutexStorage = posix_shared_memory::Storage<State<RelocatableCountingBitSet, FutexWord>>;

/// The futex event concept over posix shared memory.
pub type FutexEvent = EventImpl<
    RelocatableCountingBitSet,
    FutexWord,
    FutexStorage,
    FutexHandle<RelocatableCountingBitSet, FutexStorage>,
    FutexWaiter<RelocatableCountingBitSet, FutexStorage>,
>;

/// iceoryx2's `ipc` service with the futex event concept: every associated
/// type is `ipc`'s (iceoryx2 0.10, `service/ipc.rs`) but `Event`.
#[derive(Debug, Clone)]
pub struct FutexService {}

mod concepts {
    use std::fmt::Debug;

    use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
    use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
    use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
    use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
    use iceoryx2_cal::*;

    impl iceoryx2::service::Service for super::FutexService {
        type StaticStorage = static_storage::recommended::Ipc;
        type ConfigSerializer = serialize::recommended::Recommended;
        type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
            dynamic_storage::recommended::PersistentIpc<T>;
        type Bag = bag::recommended::Recommended;
        type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> = dynamic_storage::recommended::Ipc<T>;
        type ServiceNameHasher = hash::recommended::Recommended;
        type SharedMemory = shared_memory::recommended::Ipc<PoolAllocator>;
        type ResizableSharedMemory = resizable_shared_memory::recommended::Ipc<PoolAllocator>;
        type Connection = zero_copy_connection::recommended::Ipc;
        type Event = super::FutexEvent;
        type Monitoring = monitoring::recommended::Ipc;
        type Reactor = reactor::recommended::Ipc;
        type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> = arc_sync_policy::single_threaded::SingleThreaded<T>;
        type BlackboardMgmt<K: Send + Sync + Debug + ZeroCopySend + 'static> = dynamic_storage::recommended::Ipc<K>;
        type BlackboardPayload = shared_memory::recommended::Ipc<BumpAllocator>;
        type UniqueId = iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
    }

    impl iceoryx2::service::internal::ServiceInternal<super::FutexService> for super::FutexService {}
}
