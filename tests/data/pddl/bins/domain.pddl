; Bins with lids. open-bin has only a negative precondition and only a delete effect; reset has no
; parameters, an empty precondition and only a delete effect; close-bin has no positive precondition.
(define (domain bins)
  (:requirements :strips :typing :negative-preconditions)
  (:types bin item)
  (:predicates (closed ?b - bin) (locked ?b - bin) (in ?i - item ?b - bin) (on-table ?i - item)
               (held ?i - item) (hand-free) (alarm))
  (:action open-bin
    :parameters (?b - bin)
    :precondition (not (locked ?b))
    :effect (not (closed ?b)))
  (:action close-bin
    :parameters (?b - bin)
    :precondition (not (closed ?b))
    :effect (closed ?b))
  (:action reset
    :parameters ()
    :precondition (and)
    :effect (not (alarm)))
  (:action pick
    :parameters (?i - item)
    :precondition (and (on-table ?i) (hand-free) (not (alarm)))
    :effect (and (held ?i) (not (on-table ?i)) (not (hand-free))))
  (:action drop
    :parameters (?i - item ?b - bin)
    :precondition (and (held ?i) (not (closed ?b)))
    :effect (and (in ?i ?b) (hand-free) (not (held ?i)))))
